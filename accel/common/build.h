#pragma once
/// What every build shares: its wall time (AccelInfo::build_seconds) and the memory cap check.
#include "core/errors.h"

#include <chrono>
#include <cstdint>
#include <sstream>

namespace accelbench {

/// Wall time of a build: construct at the start of build().
class BuildClock {
public:
    /// Seconds since construction.
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    }

private:
    std::chrono::steady_clock::time_point m_start = std::chrono::steady_clock::now();
};

/// Throws UsageError when a build of accelerator `name` has grown past its max_mb parameter
/// (`bytes` so far of nodes and references).
inline void check_build_bytes(const char* name, uint64_t bytes, double max_mb) {
    if (double(bytes) > max_mb * 1048576.0) {
        std::ostringstream msg;
        msg << name << ": build exceeds max_mb=" << max_mb << " (" << bytes
            << " bytes of nodes and references so far)";
        throw UsageError(msg.str());
    }
}

} // namespace accelbench
