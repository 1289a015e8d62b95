#pragma once
/// Scene and ray builders for the conformance suite and the hard cases (HARD_CASES.md).
/// Everything is deterministic: random builders take an explicit seed.
#include "core/primitive_set.h"

#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace accelbench::test {

/// Seeded generator with the few distributions the cases need.
class Rng {
public:
    explicit Rng(uint64_t seed) : m_engine(seed) {}
    /// Uniform in [lo, hi).
    float uniform(float lo, float hi) {
        return std::uniform_real_distribution<float>(lo, hi)(m_engine);
    }
    /// Uniform integer in [lo, hi].
    int64_t integer(int64_t lo, int64_t hi) {
        return std::uniform_int_distribution<int64_t>(lo, hi)(m_engine);
    }
    /// Uniform direction on the unit sphere.
    Vec3f direction();
    /// Uniform point in the box.
    Vec3f point(const Bounds3f& b);
    std::mt19937_64& engine() { return m_engine; }

private:
    std::mt19937_64 m_engine;
};

/// Indexed triangle mesh, for builders that share vertices (closed meshes).
struct Mesh {
    std::vector<Vec3f> vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
    /// Append every triangle to `prims` in order; return the index of the first.
    uint32_t add_to(PrimitiveSet& prims, uint32_t material = 0) const;
};

/// Closed UV sphere: `rings` latitude bands (>= 2), `segments` longitude steps (>= 3), a single
/// vertex at each pole so the mesh is watertight. Vertices are centre + radius * unit vector,
/// computed in double and rounded once.
Mesh sphere_mesh(const Vec3f& center, float radius, int segments, int rings);
/// Snap every vertex to the integer grid (the tinybvh#168 recipe); connectivity is kept, so the
/// mesh stays closed (some triangles become degenerate).
Mesh snapped_to_integers(Mesh mesh);

/// Case 1: unit square z=0 split on its diagonal; T0=(0,0,0),(1,0,0),(0,1,0), T1=(1,0,0),
/// (1,1,0),(0,1,0).
PrimitiveSet split_square();
/// Fan of `n` triangles around the origin in z=0, radius 1 (vertices shared exactly).
PrimitiveSet triangle_fan(int n);
/// Square of size x size in the plane `axis` = position, centred on the other axes' 0, made of
/// n x n quads, each split into two triangles.
void add_plane_grid(PrimitiveSet& prims, int axis, float position, float size, int n);
/// Axis-aligned box as 12 triangles, in face order -x, +x, -y, +y, -z, +z (two per face).
uint32_t add_box(PrimitiveSet& prims, const Vec3f& lo, const Vec3f& hi);
/// Quad (two triangles) a, b, c, d in order; first triangle a,b,c, second a,c,d.
uint32_t add_quad(PrimitiveSet& prims, const Vec3f& a, const Vec3f& b, const Vec3f& c,
                  const Vec3f& d);
/// Random triangle soup in [-extent, extent]^3, edge length up to `size`.
PrimitiveSet random_soup(size_t n, uint64_t seed, float extent = 10.0f, float size = 2.0f);
/// Triangles, spheres and cones mixed (indices interleaved), in [-10, 10]^3.
PrimitiveSet mixed_scene(size_t n, uint64_t seed);
/// Case 12's scene: closed cube [1,2]^3 then [3,4]x[1,2]x[1,2].
PrimitiveSet two_cubes();

/// `n` rays from random points of `from` towards random points of `to` (unnormalised
/// directions of varied length), tmin 0, tmax inf.
std::vector<Ray> random_rays(size_t n, uint64_t seed, const Bounds3f& from, const Bounds3f& to);
/// random_rays between the scene box enlarged by half its extent and the scene box.
std::vector<Ray> random_rays_for(const PrimitiveSet& prims, size_t n, uint64_t seed);
/// Ray from o along d over [tmin, tmax].
Ray make_ray(const Vec3f& o, const Vec3f& d, float tmin = 0.0f, float tmax = kInf);

} // namespace accelbench::test
