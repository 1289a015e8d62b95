/// A shared library that is not a plugin (test fixture).
extern "C" int accelbench_test_not_a_plugin() {
    return 42;
}
