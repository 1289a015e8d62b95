/// Entry points written by hand with a wrong ABI version (test fixture).
#undef ACCELBENCH_PLUGIN // no generated entry points: these are defined below
#include "accel/api/plugin.h"

extern "C" [[gnu::visibility("default")]] uint32_t accelbench_plugin_abi_version() {
    return accelbench::kPluginAbiVersion + 1000;
}
extern "C" [[gnu::visibility("default")]] void accelbench_plugin_register(accelbench::PluginHost*) {
}
