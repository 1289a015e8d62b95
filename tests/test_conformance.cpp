/// Conformance suite: the hit contract, checked for every registered accelerator against
/// `linear` with the rules of accel/conformance/compare.h. New accelerators join by registering.
/// The checks live in the conformance library (accel/conformance/conformance_cases.cpp), which
/// `accelbench conformance` also runs (on plugins too); each TEST_CASE here runs one of them.
#include "support/catch_adapter.h"

using accelbench::conformance::run_in_catch;

TEST_CASE("conformance: registry lists linear and no test-only entry") {
    run_in_catch("conformance: registry lists linear and no test-only entry");
}

TEST_CASE("conformance: empty set builds and every ray misses") {
    run_in_catch("conformance: empty set builds and every ray misses");
}

TEST_CASE("conformance: one triangle") {
    run_in_catch("conformance: one triangle");
}

TEST_CASE("conformance: a negative sphere radius is the sphere of radius |r|") {
    run_in_catch("conformance: a negative sphere radius is the sphere of radius |r|");
}

TEST_CASE("conformance: random triangle soup against linear") {
    run_in_catch("conformance: random triangle soup against linear");
}

TEST_CASE("conformance: mixed triangles, spheres and cones against linear") {
    run_in_catch("conformance: mixed triangles, spheres and cones against linear");
}

TEST_CASE("conformance: invalid rays miss and leave ray and hit unchanged") {
    run_in_catch("conformance: invalid rays miss and leave ray and hit unchanged");
}

TEST_CASE("conformance: ray.tmax is set to hit.t and the interval is closed") {
    run_in_catch("conformance: ray.tmax is set to hit.t and the interval is closed");
}

TEST_CASE("conformance: tie rule, identical triangles report the lower index") {
    run_in_catch("conformance: tie rule, identical triangles report the lower index");
}

TEST_CASE("conformance: occluded agrees with intersect, stats pointer changes nothing") {
    run_in_catch("conformance: occluded agrees with intersect, stats pointer changes nothing");
}

TEST_CASE("conformance: rebuilding the same object on a second set") {
    run_in_catch("conformance: rebuilding the same object on a second set");
}

TEST_CASE("conformance: bounds contain every primitive") {
    run_in_catch("conformance: bounds contain every primitive");
}
