/// Micro-benchmarks of the intersection kernels and their accuracy variants: ray-box (plain and
/// conservative slabs), ray-triangle (watertight, Moller-Trumbore, double precision) and
/// ray-sphere (stable, naive). Each runs over a fixed set of random rays and primitives, so
/// the hit fraction (a counter) is the same for every variant of a kernel.
#include "core/intersect.h"
#include "core/primitive_set.h"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using namespace accelbench;

constexpr size_t kCount = 4096;

struct Fixture {
    std::vector<PreparedRay> rays;
    std::vector<TriangleData> triangles;
    std::vector<SphereData> spheres;
    std::vector<Bounds3f> boxes;
    Fixture() {
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> u(-1.0f, 1.0f);
        for (size_t i = 0; i < kCount; ++i) {
            Ray r;
            r.origin = Vec3f(u(rng), u(rng), -3.0f);
            r.direction = Vec3f(0.3f * u(rng), 0.3f * u(rng), 1.0f);
            rays.emplace_back(r);
            const Vec3f c(u(rng), u(rng), u(rng));
            triangles.push_back({c, c + 0.5f * Vec3f(u(rng), u(rng), u(rng)),
                                 c + 0.5f * Vec3f(u(rng), u(rng), u(rng))});
            spheres.push_back({c, 0.25f});
            Bounds3f b;
            b.extend(c);
            b.extend(c + 0.4f * Vec3f(std::fabs(u(rng)), std::fabs(u(rng)), std::fabs(u(rng))));
            boxes.push_back(b);
        }
    }
};

const Fixture& fixture() {
    static const Fixture f;
    return f;
}

template <class Kernel> void run(benchmark::State& state, Kernel kernel) {
    const Fixture& f = fixture();
    size_t hits = 0, tests = 0;
    for (auto _ : state) {
        for (size_t i = 0; i < kCount; ++i) hits += kernel(f, i) ? 1 : 0;
        tests += kCount;
    }
    state.counters["Mtests_per_s"] =
        benchmark::Counter(double(tests) / 1e6, benchmark::Counter::kIsRate);
    state.counters["hit_fraction"] = double(hits) / double(tests ? tests : 1);
}

void box_plain(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        return intersect_box<false>(f.rays[i], f.boxes[i], 0.0f, kInf);
    });
}
void box_conservative(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        return intersect_box<true>(f.rays[i], f.boxes[i], 0.0f, kInf);
    });
}
void triangle_watertight(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        KernelHit k;
        const TriangleData& t = f.triangles[i];
        return intersect_triangle_watertight(f.rays[i], t.v0, t.v1, t.v2, k);
    });
}
void triangle_moller(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        KernelHit k;
        const TriangleData& t = f.triangles[i];
        return intersect_triangle_moller(f.rays[i], t.v0, t.v1, t.v2, k);
    });
}
void triangle_double(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        KernelHit k;
        const TriangleData& t = f.triangles[i];
        return intersect_triangle_double(f.rays[i], t.v0, t.v1, t.v2, k);
    });
}
void sphere_stable(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        KernelHit k;
        return intersect_sphere_stable(f.rays[i], f.spheres[i].center, f.spheres[i].radius, k);
    });
}
void sphere_naive(benchmark::State& s) {
    run(s, [](const Fixture& f, size_t i) {
        KernelHit k;
        return intersect_sphere_naive(f.rays[i], f.spheres[i].center, f.spheres[i].radius, k);
    });
}

BENCHMARK(box_plain)->Name("kernel/box/plain");
BENCHMARK(box_conservative)->Name("kernel/box/conservative");
BENCHMARK(triangle_watertight)->Name("kernel/triangle/watertight");
BENCHMARK(triangle_moller)->Name("kernel/triangle/moller-trumbore");
BENCHMARK(triangle_double)->Name("kernel/triangle/double");
BENCHMARK(sphere_stable)->Name("kernel/sphere/stable");
BENCHMARK(sphere_naive)->Name("kernel/sphere/naive");

} // namespace

BENCHMARK_MAIN();
