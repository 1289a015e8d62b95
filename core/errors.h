#pragma once
/// Typed errors. Library code throws these and never exits; the CLI maps them to exit codes.
#include <sstream>
#include <stdexcept>
#include <string>

namespace accelbench {

/// Base of every AccelBench error.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Bad input data: carries the file, the 1-based line (0 if not line-oriented) and the value.
class InputError : public Error {
public:
    InputError(std::string file, int line, std::string what, std::string value = {})
        : Error(format(file, line, what, value)), m_file(std::move(file)), m_line(line),
          m_value(std::move(value)) {}
    const std::string& file() const { return m_file; }
    int line() const { return m_line; }
    const std::string& value() const { return m_value; }

private:
    static std::string format(const std::string& file, int line, const std::string& what,
                              const std::string& value) {
        std::ostringstream out;
        out << file;
        if (line > 0) out << ":" << line;
        out << ": " << what;
        if (!value.empty()) out << " '" << value << "'";
        return out.str();
    }
    std::string m_file;
    int m_line;
    std::string m_value;
};

/// Bad command-line usage or a bad accelerator/parameter specification.
class UsageError : public Error {
public:
    using Error::Error;
};

/// A broken internal invariant (a bug in AccelBench, not in the input).
class InvariantError : public Error {
public:
    using Error::Error;
};

} // namespace accelbench

/// Always-on invariant check that prints both operands.
#define ACCELBENCH_CHECK_OP(a, op, b)                                                              \
    do {                                                                                           \
        if (!((a)op(b))) {                                                                         \
            std::ostringstream accelbench_check_msg;                                               \
            accelbench_check_msg << __FILE__ << ":" << __LINE__                                    \
                                 << ": check failed: " #a " " #op " " #b " (" << (a) << " vs "     \
                                 << (b) << ")";                                                    \
            throw ::accelbench::InvariantError(accelbench_check_msg.str());                        \
        }                                                                                          \
    } while (0)
