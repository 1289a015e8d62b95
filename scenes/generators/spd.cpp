// Placeholder: replaced by the SPD generators.
#include "scenes/generators/spd.h"

#include "core/errors.h"

namespace accelbench {
std::vector<std::string> spd_names() { return {}; }
int spd_standard_size(const std::string&) { return 0; }
std::string generate_spd_nff(const std::string& name, int) {
    throw UsageError("unknown SPD generator '" + name + "'");
}
} // namespace accelbench
