#pragma once
/// Scene generators register by name, like accelerators: a generator spec `NAME:ARGS` (e.g.
/// `spd:balls:4`, `sphere:1000000`) goes to the generator registered as NAME. A generator is a
/// .cpp file under scenes/generators/ with one ACCELBENCH_REGISTER_GENERATOR; load_scene and
/// every command find it there, so adding one edits no other file.
#include "scenes/loaders/load.h"

#include <functional>
#include <string>
#include <vector>

namespace accelbench {

struct GeneratorEntry {
    std::string name;        ///< the spec's prefix before the first ':'
    std::string usage;       ///< e.g. "spd:NAME[:SIZE]" (for --help and error messages)
    std::string description; ///< one line
    /// Builds the scene for a whole spec ("spd:balls:4"). A bad spec throws InputError or
    /// UsageError (load_scene turns the latter into an InputError naming the spec).
    std::function<Scene(const std::string& spec, const LoadOptions& options)> make;
};

class GeneratorRegistry {
public:
    static GeneratorRegistry& instance();
    /// Registers `entry`; a second generator of the same name is an InvariantError.
    void add(GeneratorEntry entry);
    /// The generator a spec names (by its prefix before ':'), or nullptr.
    const GeneratorEntry* find_spec(const std::string& spec) const;
    /// Every registered generator, by name.
    std::vector<const GeneratorEntry*> entries() const;

private:
    std::vector<GeneratorEntry> m_entries;
};

/// "spd:NAME[:SIZE], soup:N[:SEED] or sphere:N": the usages of every generator, for messages.
std::string generator_usages();

} // namespace accelbench

#define ACCELBENCH_GENERATOR_CONCAT_(a, b) a##b
#define ACCELBENCH_GENERATOR_CONCAT(a, b) ACCELBENCH_GENERATOR_CONCAT_(a, b)
/// Registers a generator at static initialisation (inside the scenes library, which is linked
/// whole-archive): ACCELBENCH_REGISTER_GENERATOR("sphere", "sphere:N", "a tessellated unit
/// sphere", make_sphere_scene).
#define ACCELBENCH_REGISTER_GENERATOR(NAME, USAGE, DESCRIPTION, MAKE)                              \
    namespace {                                                                                    \
    const bool ACCELBENCH_GENERATOR_CONCAT(accelbench_generator_registered_, __LINE__) =           \
        (::accelbench::GeneratorRegistry::instance().add({NAME, USAGE, DESCRIPTION, MAKE}), true); \
    }
