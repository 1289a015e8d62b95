/// The hard cases of /work/shared/design/HARD_CASES.md that concern accelerators and kernels
/// (1-19, 24-36; 20-23 and 37 belong to the integrator, 33 only in its accelerator part), run
/// against every registered accelerator. Own accelerators must equal `linear` bit for bit;
/// baselines are held to the tolerance rules of accel/conformance/compare.h. The checks (and the sizing
/// notes) live in the conformance library (accel/conformance/hard_cases.cpp), which
/// `accelbench conformance` also runs on plugins; each TEST_CASE here runs one of them.
#include "support/catch_adapter.h"

using accelbench::conformance::run_in_catch;

TEST_CASE("HC01 shared edge of a split square") {
    run_in_catch("HC01 shared edge of a split square");
}

TEST_CASE("HC02 rays aimed exactly at the shared vertex of a fan") {
    run_in_catch("HC02 rays aimed exactly at the shared vertex of a fan");
}

TEST_CASE("HC03 closed tessellated sphere, rays from inside") {
    run_in_catch("HC03 closed tessellated sphere, rays from inside");
}

TEST_CASE("HC04 watertight plane of 200x200 triangle pairs") {
    run_in_catch("HC04 watertight plane of 200x200 triangle pairs");
}

TEST_CASE("HC05 integer-quantised closed mesh against an exact oracle") {
    run_in_catch("HC05 integer-quantised closed mesh against an exact oracle");
}

TEST_CASE("HC06 needle triangle and its complement") {
    run_in_catch("HC06 needle triangle and its complement");
}

TEST_CASE("HC07 zero-area triangles in front of a valid one") {
    run_in_catch("HC07 zero-area triangles in front of a valid one");
}

TEST_CASE("HC08 one triangle duplicated 10^4 times") {
    run_in_catch("HC08 one triangle duplicated 10^4 times");
}

TEST_CASE("HC09 skinny triangle at grazing angles against a double oracle") {
    run_in_catch("HC09 skinny triangle at grazing angles against a double oracle");
}

TEST_CASE("HC10 ray lying in two split planes") {
    run_in_catch("HC10 ray lying in two split planes");
}

TEST_CASE("HC11 signed zero direction components") {
    run_in_catch("HC11 signed zero direction components");
}

TEST_CASE("HC12 axis-aligned rays into a closed cube with a second one behind") {
    run_in_catch("HC12 axis-aligned rays into a closed cube with a second one behind");
}

TEST_CASE("HC13 tiny and denormal direction components") {
    run_in_catch("HC13 tiny and denormal direction components");
}

TEST_CASE("HC14 direction scaled by 1e-10, 1 and 1e10") {
    run_in_catch("HC14 direction scaled by 1e-10, 1 and 1e10");
}

TEST_CASE("HC15 NaN origins, directions and intervals") {
    run_in_catch("HC15 NaN origins, directions and intervals");
}

TEST_CASE("HC16 infinite origins and directions, tnear = -0.0") {
    run_in_catch("HC16 infinite origins and directions, tnear = -0.0");
}

TEST_CASE("HC17 zero direction") {
    run_in_catch("HC17 zero direction");
}

TEST_CASE("HC18 inactive rays: tnear = +inf, tnear > tfar") {
    run_in_catch("HC18 inactive rays: tnear = +inf, tnear > tfar");
}

TEST_CASE("HC19 closed interval at t == 1 exactly") {
    run_in_catch("HC19 closed interval at t == 1 exactly");
}

TEST_CASE("HC24 unit spheres at distance 1e4, impact parameter 1 +- k 2^-20") {
    run_in_catch("HC24 unit spheres at distance 1e4, impact parameter 1 +- k 2^-20");
}

TEST_CASE("HC25 tiny sphere far away") {
    run_in_catch("HC25 tiny sphere far away");
}

TEST_CASE("HC26 origin exactly on a unit sphere") {
    run_in_catch("HC26 origin exactly on a unit sphere");
}

TEST_CASE("HC27 flat scene: floor and ceiling, zero-thickness bounds") {
    run_in_catch("HC27 flat scene: floor and ceiling, zero-thickness bounds");
}

TEST_CASE("HC28 triangles lying in the split plane x = 0") {
    run_in_catch("HC28 triangles lying in the split plane x = 0");
}

TEST_CASE("HC29 triangle edges on grid cell boundaries") {
    run_in_catch("HC29 triangle edges on grid cell boundaries");
}

TEST_CASE("HC30 long thin scene crossed end to end") {
    run_in_catch("HC30 long thin scene crossed end to end");
}

TEST_CASE("HC31 origins on integer cell corners, signed-zero directions") {
    run_in_catch("HC31 origins on integer cell corners, signed-zero directions");
}

TEST_CASE("HC32 empty scene, one triangle, one triangle among far-away misses") {
    run_in_catch("HC32 empty scene, one triangle, one triangle among far-away misses");
}

TEST_CASE("HC33 garbage input dropped identically, then agreement") {
    run_in_catch("HC33 garbage input dropped identically, then agreement");
}

TEST_CASE("HC34 rebuilt 10 times, traced with 1 and 2 threads") {
    run_in_catch("HC34 rebuilt 10 times, traced with 1 and 2 threads");
}

TEST_CASE("HC35 rays traced in order, reversed, shuffled and interleaved") {
    run_in_catch("HC35 rays traced in order, reversed, shuffled and interleaved");
}

TEST_CASE("HC36 all-hits query: closest hit is the min-t element") {
    run_in_catch("HC36 all-hits query: closest hit is the min-t element");
}

TEST_CASE("HC13 HC15 HC16 timing ratios", "[.timing]") {
    run_in_catch("HC13 HC15 HC16 timing ratios");
}
