#pragma once
/// Seeded random numbers and random primitive soups shared by the accelerator tests (test_bvh,
/// test_bvh_wide). The engine and the order of draws are part of each test's cases: changing
/// either changes every scene and ray those tests check. A namespace of its own: the conformance
/// library's test::Rng (std::mt19937_64) and test::mixed_scene are other sequences.
#include "core/primitive_set.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>

namespace accelbench::test::soup {

/// Uniform draws from a std::mt19937 with a fixed seed (the distributions are the standard
/// library's, so the sequence is fixed for one standard library).
class Rng {
public:
    /// A generator with the fixed `seed`.
    explicit Rng(uint32_t seed) : m_gen(seed) {}
    /// Uniform in [lo, hi).
    float uniform(float lo, float hi) {
        return std::uniform_real_distribution<float>(lo, hi)(m_gen);
    }
    /// Uniform in [0, n); precondition n > 0.
    uint32_t index(size_t n) {
        return uint32_t(std::uniform_int_distribution<size_t>(0, n - 1)(m_gen));
    }
    /// Uniform in the box [lo, hi) (x, then y, then z drawn).
    Vec3f in_box(const Vec3f& lo, const Vec3f& hi) {
        return Vec3f(uniform(lo.x, hi.x), uniform(lo.y, hi.y), uniform(lo.z, hi.z));
    }
    /// A direction (not normalised) uniform in the unit ball, not near zero.
    Vec3f direction() {
        for (;;) {
            const Vec3f d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
            const float l2 = glm::dot(d, d);
            if (l2 > 1e-4f && l2 <= 1.0f) return d;
        }
    }
    /// Uniform in [lo, hi) rounded to a multiple of 1/`steps` (`steps` a power of two, so the
    /// result is exact and axis-aligned or aimed rays through it stay exact).
    float dyadic(float lo, float hi, float steps) {
        return std::round(uniform(lo, hi) * steps) / steps;
    }

private:
    std::mt19937 m_gen;
};

/// A triangle with each vertex uniform in the cube `centre` +- `size`.
void add_random_triangle(PrimitiveSet& prims, Rng& rng, const Vec3f& centre, float size);

/// `n` random triangles centred in [-1,1]^3: every tenth (i % 10 == 0) of half-size `large`
/// (long overlapping boxes), the others of half-size `small`.
PrimitiveSet triangles(uint32_t seed, size_t n, float small, float large);

/// `n` primitives centred in [-1,1]^3, interleaved: triangles (half-size 0.1), spheres (radius
/// 0.01 to 0.1) and cones (radii 0 to 0.08, length up to 0.2).
PrimitiveSet mixed(uint32_t seed, size_t n);

/// A dyadic grid of cells x cells quads (two triangles each) covering [-1,1]^2 in the plane
/// `axis` = `offset`.
void add_sheet(PrimitiveSet& prims, int axis, float offset, int cells);

} // namespace accelbench::test::soup
