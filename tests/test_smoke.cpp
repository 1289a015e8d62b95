#include "support/test_support.h"
#include <catch2/catch.hpp>
TEST_CASE("linear is registered") {
    CHECK(accelbench::Registry::instance().find("linear"));
}
