// Placeholder: replaced by the real dispatcher (JSON, NFF, OBJ, PLY, spd:).
#include "core/loaders/load.h"

#include "core/errors.h"

namespace accelbench {
Scene load_scene(const std::string& arg) { throw InputError(arg, 0, "loaders not built yet"); }
} // namespace accelbench
