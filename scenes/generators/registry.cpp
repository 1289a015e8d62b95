#include "scenes/generators/registry.h"

#include "core/errors.h"

#include <algorithm>

namespace accelbench {

GeneratorRegistry& GeneratorRegistry::instance() {
    static GeneratorRegistry registry;
    return registry;
}

void GeneratorRegistry::add(GeneratorEntry entry) {
    for (const GeneratorEntry& e : m_entries)
        if (e.name == entry.name)
            throw InvariantError("scene generator '" + entry.name + "' registered twice");
    m_entries.push_back(std::move(entry));
}

const GeneratorEntry* GeneratorRegistry::find_spec(const std::string& spec) const {
    const size_t colon = spec.find(':');
    if (colon == std::string::npos) return nullptr;
    const std::string name = spec.substr(0, colon);
    for (const GeneratorEntry& e : m_entries)
        if (e.name == name) return &e;
    return nullptr;
}

std::vector<const GeneratorEntry*> GeneratorRegistry::entries() const {
    std::vector<const GeneratorEntry*> out;
    for (const GeneratorEntry& e : m_entries) out.push_back(&e);
    std::sort(out.begin(), out.end(),
              [](const GeneratorEntry* a, const GeneratorEntry* b) { return a->name < b->name; });
    return out;
}

std::string generator_usages() {
    const std::vector<const GeneratorEntry*> all = GeneratorRegistry::instance().entries();
    std::string out;
    for (size_t i = 0; i < all.size(); ++i) {
        if (i) out += i + 1 == all.size() ? " or " : ", ";
        out += all[i]->usage;
    }
    return out;
}

} // namespace accelbench
