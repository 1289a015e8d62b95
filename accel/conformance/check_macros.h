#pragma once
/// Catch2-like assertion macros for the case files of the conformance library ONLY (never include
/// this next to catch2/catch.hpp). They record into the running case (conformance.h), so the
/// case bodies read exactly like the Catch2 tests they came from.
#include "accel/conformance/conformance.h"

#define ACCELBENCH_CONF_CAT2(a, b) a##b
#define ACCELBENCH_CONF_CAT(a, b) ACCELBENCH_CONF_CAT2(a, b)

/// Define a case of `suite` named `name` (the Catch2 test name); the body follows in braces.
#define ACCELBENCH_CASE_IMPL(suite, name, hidden, fn)                                              \
    static void fn();                                                                              \
    static const ::accelbench::conformance::detail::CaseRegistrar ACCELBENCH_CONF_CAT(             \
        fn, _registrar)(suite, name, hidden, &fn);                                                 \
    static void fn()
#define ACCELBENCH_CASE(suite, name)                                                               \
    ACCELBENCH_CASE_IMPL(suite, name, false, ACCELBENCH_CONF_CAT(accelbench_case_, __LINE__))
#define ACCELBENCH_HIDDEN_CASE(suite, name)                                                        \
    ACCELBENCH_CASE_IMPL(suite, name, true, ACCELBENCH_CONF_CAT(accelbench_case_, __LINE__))

#define ACCELBENCH_CONF_CHECK(macro, require, negate, ...)                                         \
    ::accelbench::conformance::detail::check(negate != bool(__VA_ARGS__), #__VA_ARGS__, macro,     \
                                             __FILE__, __LINE__, require)

#define CHECK(...) ACCELBENCH_CONF_CHECK("CHECK", false, false, __VA_ARGS__)
#define CHECK_FALSE(...) ACCELBENCH_CONF_CHECK("CHECK_FALSE", false, true, __VA_ARGS__)
#define REQUIRE(...) ACCELBENCH_CONF_CHECK("REQUIRE", true, false, __VA_ARGS__)
#define REQUIRE_FALSE(...) ACCELBENCH_CONF_CHECK("REQUIRE_FALSE", true, true, __VA_ARGS__)
#define INFO(msg)                                                                                  \
    const ::accelbench::conformance::detail::ScopedInfo ACCELBENCH_CONF_CAT(                       \
        accelbench_info_, __LINE__)(::accelbench::conformance::detail::MessageBuilder() << msg)
#define UNSCOPED_INFO(msg)                                                                         \
    ::accelbench::conformance::detail::unscoped_info(                                              \
        (::accelbench::conformance::detail::MessageBuilder() << msg).str())
#define WARN(msg)                                                                                  \
    ::accelbench::conformance::detail::warn(                                                       \
        (::accelbench::conformance::detail::MessageBuilder() << msg).str())
