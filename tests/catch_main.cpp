// Catch2's main for every test executable. A test file may define
// accelbench_register_runtime_tests() to register test cases at run time, once every static
// initialiser has run (tests/support/catch_adapter.h: one test per conformance-library case).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

__attribute__((weak)) void accelbench_register_runtime_tests();

int main(int argc, char* argv[]) {
    if (accelbench_register_runtime_tests) accelbench_register_runtime_tests();
    return Catch::Session().run(argc, argv);
}
