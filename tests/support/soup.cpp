#include "support/soup.h"

namespace accelbench::test::soup {

void add_random_triangle(PrimitiveSet& prims, Rng& rng, const Vec3f& centre, float size) {
    const Vec3f e(size);
    prims.add_triangle(centre + rng.in_box(-e, e), centre + rng.in_box(-e, e),
                       centre + rng.in_box(-e, e), 0);
}

PrimitiveSet triangles(uint32_t seed, size_t n, float small, float large) {
    PrimitiveSet prims;
    Rng rng(seed);
    for (size_t i = 0; i < n; ++i)
        add_random_triangle(prims, rng, rng.in_box(Vec3f(-1), Vec3f(1)),
                            i % 10 == 0 ? large : small);
    return prims;
}

PrimitiveSet mixed(uint32_t seed, size_t n) {
    PrimitiveSet prims;
    Rng rng(seed);
    for (size_t i = 0; i < n; ++i) {
        const Vec3f c = rng.in_box(Vec3f(-1), Vec3f(1));
        switch (i % 3) {
        case 0:
            add_random_triangle(prims, rng, c, 0.1f);
            break;
        case 1:
            prims.add_sphere(c, rng.uniform(0.01f, 0.1f), 0);
            break;
        default:
            prims.add_cone(c, rng.uniform(0.0f, 0.08f), c + 0.2f * rng.direction(),
                           rng.uniform(0.0f, 0.08f), 0);
        }
    }
    return prims;
}

void add_sheet(PrimitiveSet& prims, int axis, float offset, int cells) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const float step = 2.0f / float(cells);
    auto vertex = [&](int i, int j) {
        Vec3f p(0.0f);
        p[axis] = offset;
        p[a1] = -1.0f + step * float(i);
        p[a2] = -1.0f + step * float(j);
        return p;
    };
    for (int i = 0; i < cells; ++i)
        for (int j = 0; j < cells; ++j) {
            prims.add_triangle(vertex(i, j), vertex(i + 1, j), vertex(i, j + 1), 0);
            prims.add_triangle(vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1), 0);
        }
}

} // namespace accelbench::test::soup
