/// `grid`: uniform grid, CSR cell lists, 3D-DDA (Amanatides & Woo 1987). See README.md.
#include "accel/grid/grid.h"
#include "accel/api/prune_window.h"
#include "accel/common/build.h"
#include "accel/common/mailbox.h"
#include "accel/common/triangle_box.h"

#include "core/errors.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace accelbench {
namespace {

/// Relative slack on t when deciding that the walk may stop (or where it starts): covers the
/// rounding of the plane-crossing times and of the kernels' t, so a hit just behind a cell
/// boundary is never cut off. Extra cells cost time only; results do not depend on it.
constexpr float kSlack = 1.0f / 4096.0f;
/// Insertion margin relative to the scene's size/magnitude: primitives are also inserted into
/// cells within this distance, so a cell the DDA skips at a near-corner crossing (computed
/// crossing order differs from the exact one) holds nothing the ray could have hit there.
constexpr double kMarginScale = 1.0 / 262144.0; // 2^-18
/// Largest accepted number of cells along one axis (keeps plane positions monotone in float).
constexpr uint32_t kMaxAxisCells = 1u << 20;

/// Parses "0", "N" or "NXxNYxNZ"; throws UsageError otherwise.
std::array<uint32_t, 3> parse_resolution(const std::string& s) {
    auto bad = [&]() {
        std::ostringstream msg;
        msg << "accelerator 'grid': parameter resolution='" << s
            << "' is not 0 (use lambda), N or NXxNYxNZ with integers in [1, " << kMaxAxisCells
            << "]";
        throw UsageError(msg.str());
    };
    std::vector<uint32_t> parts;
    size_t pos = 0;
    while (true) {
        const size_t x = s.find('x', pos);
        const std::string item = s.substr(pos, x == std::string::npos ? x : x - pos);
        if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos) bad();
        if (item.size() > 8) bad();
        parts.push_back(uint32_t(std::strtoul(item.c_str(), nullptr, 10)));
        if (x == std::string::npos) break;
        pos = x + 1;
    }
    if (parts.size() == 1 && parts[0] == 0) return {0, 0, 0};
    if (parts.size() == 1) parts = {parts[0], parts[0], parts[0]};
    if (parts.size() != 3) bad();
    for (uint32_t n : parts)
        if (n < 1 || n > kMaxAxisCells) bad();
    return {parts[0], parts[1], parts[2]};
}

double positive_real(const Params& p, const char* key) {
    const double v = p.real(key, -1e300, 1e300);
    if (!(v > 0.0))
        throw UsageError(std::string("accelerator 'grid': parameter ") + key + "='" + p.text(key) +
                         "' must be > 0");
    return v;
}

} // namespace

GridAccel::GridAccel(const Params& p) {
    m_lambda = positive_real(p, "lambda");
    m_requested = parse_resolution(p.text("resolution"));
    m_exact_insert = p.choice("insert", {"bbox", "exact"}) == "exact";
    m_mailbox = p.boolean("mailbox");
    m_max_mb = positive_real(p, "max_mb");
}

void GridAccel::choose_resolution(const PrimitiveSet& prims) {
    const Vec3f ext = m_bounds.extent();
    const float longest = std::max({ext.x, ext.y, ext.z});
    if (m_requested[0] != 0) {
        for (int a = 0; a < 3; ++a) m_res[a] = ext[a] > 0.0f ? m_requested[a] : 1;
        return;
    }
    // Density heuristic: about lambda * N^(1/3) cells along the longest axis, cubic cells.
    const double along_longest = std::clamp(std::round(m_lambda * std::cbrt(double(prims.size()))),
                                            1.0, double(kMaxAxisCells));
    for (int a = 0; a < 3; ++a) {
        // Zero-extent (flat) axes get one cell and no division by their extent.
        if (!(ext[a] > 0.0f)) {
            m_res[a] = 1;
            continue;
        }
        const double n = std::round(double(ext[a]) / double(longest) * along_longest);
        m_res[a] = uint32_t(std::clamp(n, 1.0, double(kMaxAxisCells)));
    }
    // Large overlapping primitives (10^4 copies of one triangle) would put every primitive in
    // most cells: shrink the resolution while the estimated references exceed
    // kMaxRefsPerPrim per primitive plus one per cell, so memory stays bounded. The estimate is
    // the expected count for a box at a random position (extent/cell + 1 cells per axis): the
    // worst case (+2) made a random soup of cell-sized triangles lose 4/5 of its resolution
    // on each axis. Steps of 3/4 keep the final resolution close to the largest that fits.
    constexpr double kMaxRefsPerPrim = 16.0;
    for (;;) {
        double refs = 0.0;
        for (uint32_t i = 0; i < prims.size(); ++i) {
            const Vec3f e = prims.bounds(i).extent();
            double cells = 1.0;
            for (int a = 0; a < 3; ++a) {
                const double cell = ext[a] > 0.0f ? double(ext[a]) / double(m_res[a]) : 1.0;
                cells *= std::min(double(m_res[a]), double(e[a]) / cell + 1.0);
            }
            refs += cells;
        }
        const double cells_total = double(m_res[0]) * double(m_res[1]) * double(m_res[2]);
        if (refs <= kMaxRefsPerPrim * double(prims.size()) + cells_total) break;
        if (m_res[0] == 1 && m_res[1] == 1 && m_res[2] == 1) break;
        for (auto& r : m_res) r = std::max(1u, uint32_t(double(r) * 0.75));
    }
}

std::array<uint32_t, 2> GridAccel::cell_range(int axis, float x0, float x1) const {
    const std::vector<float>& pl = m_planes[axis];
    const uint32_t n = m_res[axis];
    // Cell i overlaps [x0, x1] iff pl[i] <= x1 and pl[i+1] >= x0 (closed).
    uint32_t lo = uint32_t(std::lower_bound(pl.begin() + 1, pl.end(), x0) - (pl.begin() + 1));
    const long hi_l = long(std::upper_bound(pl.begin(), pl.end() - 1, x1) - pl.begin()) - 1;
    uint32_t hi = uint32_t(std::max(0L, hi_l));
    lo = std::min(lo, n - 1);
    hi = std::min(hi, n - 1);
    if (lo > hi) lo = hi; // cannot happen for boxes inside the bounds; stay safe
    return {lo, hi};
}

bool GridAccel::cell_overlaps(const PrimitiveSet& prims, uint32_t prim, uint32_t x, uint32_t y,
                              uint32_t z) const {
    if (!m_exact_insert || prims.kind(prim) != PrimKind::Triangle) return true;
    const double m = m_margin;
    const Vec3d lo(double(m_planes[0][x]) - m, double(m_planes[1][y]) - m,
                   double(m_planes[2][z]) - m);
    const Vec3d hi(double(m_planes[0][x + 1]) + m, double(m_planes[1][y + 1]) + m,
                   double(m_planes[2][z + 1]) + m);
    return triangle_box_overlap(prims.triangle(prim), lo, hi);
}

void GridAccel::build(const PrimitiveSet& prims) {
    const BuildClock clock;
    m_prims = &prims;
    m_bounds = prims.total_bounds();
    m_res = {0, 0, 0};
    m_offsets.clear();
    m_refs.clear();
    for (auto& p : m_planes) p.clear();
    m_nonempty = 0;
    if (prims.empty()) {
        m_build_seconds = 0.0;
        return;
    }
    choose_resolution(prims);
    const double cap_bytes = m_max_mb * 1048576.0;
    const double cells_d = double(m_res[0]) * double(m_res[1]) * double(m_res[2]);
    auto too_big = [&](double refs) {
        std::ostringstream msg;
        msg << "accelerator 'grid': a " << m_res[0] << "x" << m_res[1] << "x" << m_res[2]
            << " grid";
        if (refs > 0) msg << " with at least " << uint64_t(refs) << " references";
        msg << " needs " << ((cells_d + 1.0 + refs) * 4.0 / 1048576.0)
            << " MB, more than max_mb=" << m_max_mb
            << " (lower lambda or resolution, or raise max_mb)";
        throw UsageError(msg.str());
    };
    if ((cells_d + 1.0) * 4.0 > cap_bytes) too_big(0.0);
    const size_t cells = size_t(m_res[0]) * m_res[1] * m_res[2];

    const Vec3f ext = m_bounds.extent();
    float magnitude = std::max({ext.x, ext.y, ext.z});
    for (int a = 0; a < 3; ++a)
        magnitude = std::max({magnitude, std::fabs(m_bounds.lo[a]), std::fabs(m_bounds.hi[a])});
    m_margin = float(double(magnitude) * kMarginScale);
    for (int a = 0; a < 3; ++a) {
        const uint32_t n = m_res[a];
        const float lo = m_bounds.lo[a], hi = m_bounds.hi[a];
        const float cell = (hi - lo) / float(n);
        m_planes[a].resize(n + 1);
        for (uint32_t j = 0; j <= n; ++j) m_planes[a][j] = lo + float(j) * cell;
        m_planes[a][n] = hi; // exact outer faces; interior planes stay monotone
        m_inv_cell[a] = ext[a] > 0.0f ? float(double(n) / double(ext[a])) : 0.0f;
    }

    // Pass 1 counts references per cell, pass 2 fills them (CSR, no per-cell vectors).
    m_offsets.assign(cells + 1, 0);
    const uint32_t nx = m_res[0], ny = m_res[1];
    auto for_each_cell = [&](uint32_t prim, auto&& f) {
        const Bounds3f& b = prims.bounds(prim);
        std::array<std::array<uint32_t, 2>, 3> r;
        for (int a = 0; a < 3; ++a) r[a] = cell_range(a, b.lo[a] - m_margin, b.hi[a] + m_margin);
        for (uint32_t z = r[2][0]; z <= r[2][1]; ++z)
            for (uint32_t y = r[1][0]; y <= r[1][1]; ++y)
                for (uint32_t x = r[0][0]; x <= r[0][1]; ++x)
                    if (cell_overlaps(prims, prim, x, y, z)) f((size_t(z) * ny + y) * nx + x);
        return r;
    };
    const uint32_t n_prims = uint32_t(prims.size());
    uint64_t total = 0;
    const double refs_cap = cap_bytes / 4.0 - cells_d - 1.0;
    for (uint32_t i = 0; i < n_prims; ++i) {
        if (!m_exact_insert || prims.kind(i) != PrimKind::Triangle) {
            // Check the product before touching 10^12 cells of one huge box.
            const Bounds3f& b = prims.bounds(i);
            double product = 1.0;
            for (int a = 0; a < 3; ++a) {
                const auto r = cell_range(a, b.lo[a] - m_margin, b.hi[a] + m_margin);
                product *= double(r[1] - r[0] + 1);
            }
            if (double(total) + product > refs_cap) too_big(double(total) + product);
        }
        for_each_cell(i, [&](size_t c) {
            ++m_offsets[c];
            ++total;
        });
        if (double(total) > refs_cap) too_big(double(total));
    }
    ACCELBENCH_CHECK_OP(total, <, uint64_t(0xffffffffu));
    // Inclusive prefix sums = cell ends; filling prims in reverse decrements them to starts and
    // leaves each cell's list in ascending primitive order.
    uint32_t running = 0;
    for (size_t c = 0; c < cells; ++c) {
        if (m_offsets[c]) ++m_nonempty;
        running += m_offsets[c];
        m_offsets[c] = running;
    }
    m_offsets[cells] = running;
    std::vector<uint32_t> refs(total);
    for (uint32_t i = n_prims; i-- > 0;)
        for_each_cell(i, [&](size_t c) { refs[--m_offsets[c]] = i; });
    // Triangle copies for the leaf fast path, unless they would break the memory cap.
    const double bytes =
        (cells_d + 1.0 + double(total)) * 4.0 + double(LeafRefs::copy_bytes(prims, total));
    m_refs.assign(prims, std::move(refs), bytes <= cap_bytes);
    m_build_seconds = clock.seconds();
}

template <class Visit> void GridAccel::walk(PreparedRay& r, Visit&& visit) const {
    if (m_offsets.empty()) return;
    float t_enter = 0.0f;
    // Clip with the widened upper bound of the hierarchies: on flat bounds the computed entry
    // can lie an ulp beyond a hit whose t equals tmax (found by tests/test_property.cpp).
    const PruneWindow window(r, max_abs_coordinate(m_bounds));
    if (!intersect_box<true>(r, m_bounds, r.ray.tmin, window.upper(r.ray.tmax), &t_enter)) return;
    if (!(t_enter < kInf)) return; // d = 0 on an axis outside the slab with tmax = inf
    // Start slightly early so a hit just before the computed entry point is not cut off.
    const float t_start = t_enter * (1.0f - kSlack);
    int32_t cell[3], step[3], n[3];
    float t_next[3];
    for (int a = 0; a < 3; ++a) {
        const std::vector<float>& pl = m_planes[a];
        n[a] = int32_t(m_res[a]);
        const float o = r.ray.origin[a], d = r.ray.direction[a];
        if (d == 0.0f) {
            // Never crosses a plane on this axis (and no 0*inf): locate the origin exactly.
            // On a plane, the upper cell is chosen; primitives touching the plane are in both.
            const long i = long(std::upper_bound(pl.begin(), pl.end(), o) - pl.begin()) - 1;
            cell[a] = int32_t(std::clamp(i, 0L, long(n[a] - 1)));
            step[a] = 0;
            t_next[a] = kInf;
            continue;
        }
        // Crossing time of plane j; division (not inv_dir) keeps tiny/denormal d free of NaN,
        // and is monotone in j, so the walk below is consistent with the start cell.
        auto cross = [&](int32_t j) { return (pl[size_t(j)] - o) / d; };
        const float g = (o + t_start * d - pl[0]) * m_inv_cell[a];
        int32_t i = g >= 0.0f ? (g < float(n[a] - 1) ? int32_t(g) : n[a] - 1) : 0; // NaN -> 0
        if (d > 0.0f) {
            while (i > 0 && cross(i) > t_start) --i;
            while (i + 1 < n[a] && cross(i + 1) <= t_start) ++i;
            step[a] = 1;
            t_next[a] = cross(i + 1);
        } else {
            while (i + 1 < n[a] && cross(i + 1) > t_start) ++i;
            while (i > 0 && cross(i) <= t_start) --i;
            step[a] = -1;
            t_next[a] = cross(i);
        }
        cell[a] = i;
    }
    // The linear cell index moves by a fixed stride per step on each axis; `out` is the cell
    // coordinate that leaves the grid, so one compare ends the walk.
    const int64_t stride[3] = {int64_t(step[0]), int64_t(step[1]) * n[0],
                               int64_t(step[2]) * n[0] * n[1]};
    const int32_t out[3] = {step[0] > 0 ? n[0] : -1, step[1] > 0 ? n[1] : -1,
                            step[2] > 0 ? n[2] : -1};
    // The plane crossed next on each axis is planes[cell + plane_offset].
    const int32_t plane_offset[3] = {step[0] > 0, step[1] > 0, step[2] > 0};
    int64_t index = (int64_t(cell[2]) * n[1] + cell[1]) * n[0] + cell[0];
    const uint32_t max_steps = m_res[0] + m_res[1] + m_res[2] + 3;
    for (uint32_t s = 0; s < max_steps; ++s) {
        const int a = t_next[0] <= t_next[1] ? (t_next[0] <= t_next[2] ? 0 : 2)
                                             : (t_next[1] <= t_next[2] ? 1 : 2);
        const float t_exit = t_next[a];
        if (!visit(size_t(index), cell, t_exit)) return;
        if (!(t_exit < kInf)) return; // never leaves this cell
        cell[a] += step[a];
        if (cell[a] == out[a]) return;
        index += stride[a];
        const float pj = m_planes[a][size_t(cell[a] + plane_offset[a])];
        t_next[a] = (pj - r.ray.origin[a]) / r.ray.direction[a];
    }
}

/// The walk may stop after a cell whose exit lies beyond the current tmax (with slack): any
/// later cell starts there, so it cannot hold a closer hit nor an equal-t tie.
static inline bool keep_walking(float t_exit, float tmax) {
    return !(t_exit > tmax * (1.0f + kSlack));
}

template <bool kStats, bool kAny, LeafMode kMode>
bool GridAccel::traverse(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
    const StatsCounter<kStats> count{stats};
    Mailbox mailbox;
    bool found = false;
    walk(r, [&](size_t c, const int32_t*, float t_exit) {
        count.step();
        const uint32_t begin = m_offsets[c], end = m_offsets[c + 1];
        if (begin != end) count.leaf();
        for (uint32_t k = begin; k < end; ++k) {
            if (m_mailbox && mailbox.seen(m_refs[k])) continue;
            count.test();
            if constexpr (kAny) {
                if (m_refs.occluded<kMode>(k, r)) {
                    found = true;
                    return false;
                }
            } else {
                found |= m_refs.intersect<kMode>(k, r, *hit);
            }
        }
        return keep_walking(t_exit, r.ray.tmax);
    });
    return found;
}

std::vector<std::array<uint32_t, 3>> GridAccel::cell_path(const Ray& ray) const {
    std::vector<std::array<uint32_t, 3>> path;
    PreparedRay r(ray);
    if (!r.valid) return path;
    walk(r, [&](size_t, const int32_t* cell, float t_exit) {
        path.push_back({uint32_t(cell[0]), uint32_t(cell[1]), uint32_t(cell[2])});
        return keep_walking(t_exit, r.ray.tmax);
    });
    return path;
}

AccelInfo GridAccel::info() const {
    const uint64_t cells = m_offsets.empty() ? 0 : m_offsets.size() - 1;
    const uint64_t bytes =
        sizeof(*this) + m_offsets.size() * sizeof(uint32_t) + m_refs.bytes() +
        (m_planes[0].size() + m_planes[1].size() + m_planes[2].size()) * sizeof(float);
    AccelInfo info = leaf_info(cells, m_nonempty, 0, m_refs, m_prims, bytes, m_build_seconds);
    info.extra["empty_cells"] = double(cells - m_nonempty);
    info.extra["cells_x"] = m_res[0];
    info.extra["cells_y"] = m_res[1];
    info.extra["cells_z"] = m_res[2];
    std::ostringstream details;
    details << m_res[0] << "x" << m_res[1] << "x" << m_res[2]
            << " cells, insert=" << (m_exact_insert ? "exact" : "bbox");
    info.details = details.str();
    return info;
}

ACCELBENCH_REGISTER_ACCELERATOR(
    GridAccel, "grid", "uniform grid, CSR cell lists, 3D-DDA (Amanatides & Woo 1987)", kCapAll,
    {{"lambda", "1.5", "density: about lambda*N^(1/3) cells along the longest axis (> 0)"},
     {"resolution", "0", "cells per axis: 0 = use lambda, N, or NXxNYxNZ"},
     {"insert", "bbox",
      "bbox = every cell the primitive's box overlaps; exact = triangle-box "
      "overlap test (Akenine-Moller 2001) for triangles"},
     {"mailbox", "true", "skip primitives already tested by this ray (per-ray, on the stack)"},
     {"max_mb", "4096", "memory cap in MB; a larger build throws"}});

} // namespace accelbench
