#include "accel/api/plugin.h"

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <sstream>

namespace accelbench {
namespace {

/// Where each plugin-provided accelerator came from, and the loaded files.
struct PluginState {
    std::vector<LoadedPlugin> plugins;
    std::vector<std::string> canonical; ///< canonical path of plugins[i]
};

PluginState& state() {
    static PluginState s;
    return s;
}

/// Wraps an accelerator created by a plugin: an exception escaping the plugin's code becomes a
/// PluginError naming the plugin, the accelerator and the call (the boundary the host trusts).
class GuardedAccelerator final : public Accelerator {
public:
    GuardedAccelerator(std::unique_ptr<Accelerator> inner, std::string plugin, std::string name)
        : m_inner(std::move(inner)), m_plugin(std::move(plugin)), m_name(std::move(name)) {}

    void build(const PrimitiveSet& prims) override {
        guard("build", [&] { m_inner->build(prims); });
    }
    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        return guard("intersect", [&] { return m_inner->intersect(ray, hit, stats); });
    }
    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        return guard("occluded", [&] { return m_inner->occluded(ray, stats); });
    }
    Bounds3f bounds() const override {
        return guard("bounds", [&] { return m_inner->bounds(); });
    }
    AccelInfo info() const override {
        return guard("info", [&] { return m_inner->info(); });
    }
    bool exact() const override {
        return guard("exact", [&] { return m_inner->exact(); });
    }

private:
    template <typename F> auto guard(const char* call, F&& f) const -> decltype(f()) {
        try {
            return f();
        } catch (const std::exception& e) {
            throw PluginError(message(call) + ": " + e.what());
        } catch (...) {
            throw PluginError(message(call) + ": an exception not derived from std::exception");
        }
    }
    std::string message(const char* call) const {
        return "plugin '" + m_plugin + "': accelerator '" + m_name + "' threw in " + call + "()";
    }

    std::unique_ptr<Accelerator> m_inner;
    std::string m_plugin;
    std::string m_name;
};

/// Collects the entries a plugin hands over, so they can be validated before any is added.
class CollectingHost final : public PluginHost {
public:
    void add(AcceleratorEntry entry) override { entries.push_back(std::move(entry)); }
    std::vector<AcceleratorEntry> entries;
};

} // namespace

const LoadedPlugin& load_plugin(const std::string& path) {
    PluginState& s = state();
    std::error_code ec;
    const std::filesystem::path canonical = std::filesystem::weakly_canonical(path, ec);
    const std::string key = ec ? path : canonical.string();
    for (size_t i = 0; i < s.canonical.size(); ++i)
        if (s.canonical[i] == key) return s.plugins[i];
    if (!std::filesystem::exists(path, ec))
        throw PluginError("plugin '" + path + "': no such file");

    // dlopen searches the library path for names without '/', which is never what is meant.
    const std::string open_path = path.find('/') == std::string::npos ? "./" + path : path;
    // RTLD_NOW: an undefined symbol is an error here, not a crash later. RTLD_LOCAL: plugins do
    // not see each other's symbols.
    dlerror();
    void* handle = dlopen(open_path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* err = dlerror();
        throw PluginError("plugin '" + path + "': cannot load: " + (err ? err : "unknown error"));
    }
    // Never dlclose, not even on failure: entries collected from the plugin (std::function
    // holding its code) are destroyed during unwinding, and a library built without
    // ACCELBENCH_PLUGIN may have registered into the host at load time. The process exits anyway.
    auto fail = [&](const std::string& what) {
        throw PluginError("plugin '" + path + "': " + what);
    };
    using AbiFn = uint32_t (*)();
    using RegisterFn = void (*)(PluginHost*);
    auto abi = reinterpret_cast<AbiFn>(dlsym(handle, ACCELBENCH_PLUGIN_ABI_SYMBOL));
    auto reg = reinterpret_cast<RegisterFn>(dlsym(handle, ACCELBENCH_PLUGIN_REGISTER_SYMBOL));
    for (const auto& [fn, name] :
         {std::pair<bool, const char*>{abi != nullptr, ACCELBENCH_PLUGIN_ABI_SYMBOL},
          {reg != nullptr, ACCELBENCH_PLUGIN_REGISTER_SYMBOL}})
        if (!fn)
            fail(std::string("missing symbol ") + name +
                 ": not an AccelBench plugin (build it with accelbench_add_plugin, or compile "
                 "its registration macro with -DACCELBENCH_PLUGIN)");
    const uint32_t version = abi();
    if (version != kPluginAbiVersion) {
        std::ostringstream m;
        m << "plugin ABI version mismatch: built for version " << version
          << ", this accelbench has version " << kPluginAbiVersion
          << " (rebuild the plugin against this installation)";
        fail(m.str());
    }
    CollectingHost host;
    try {
        reg(&host);
    } catch (const std::exception& e) {
        fail(std::string("registration threw: ") + e.what());
    }
    if (host.entries.empty()) fail("registers no accelerator");
    Registry& registry = Registry::instance();
    for (size_t i = 0; i < host.entries.size(); ++i) {
        const std::string& name = host.entries[i].name;
        if (name.empty() || name.find_first_of(":,= ") != std::string::npos)
            fail("accelerator name '" + name + "' is empty or contains ':', ',', '=' or ' '");
        if (registry.find(name)) {
            const std::string owner = plugin_of(name);
            fail("accelerator '" + name + "' is already registered" +
                 (owner.empty() ? " (built in)" : " by plugin '" + owner + "'"));
        }
        for (size_t j = 0; j < i; ++j)
            if (host.entries[j].name == name) fail("accelerator '" + name + "' registered twice");
        if (!host.entries[i].factory) fail("accelerator '" + name + "' has no factory");
    }

    LoadedPlugin loaded;
    loaded.path = path;
    for (AcceleratorEntry& entry : host.entries) {
        loaded.accelerators.push_back(entry.name);
        AcceleratorFactory inner = std::move(entry.factory);
        entry.factory = [inner, path, name = entry.name](const Params& p) {
            std::unique_ptr<Accelerator> accel;
            try {
                accel = inner(p);
            } catch (const UsageError& e) {
                throw PluginError("plugin '" + path + "': " + e.what()); // bad parameters
            } catch (const std::exception& e) {
                throw PluginError("plugin '" + path + "': accelerator '" + name +
                                  "' threw while being created: " + e.what());
            }
            if (!accel)
                throw PluginError("plugin '" + path + "': accelerator '" + name +
                                  "' factory returned null");
            return std::unique_ptr<Accelerator>(
                std::make_unique<GuardedAccelerator>(std::move(accel), path, name));
        };
        registry.add(std::move(entry));
    }
    // The handle is never closed: the registered factories and vtables live in the library.
    s.plugins.push_back(std::move(loaded));
    s.canonical.push_back(key);
    return s.plugins.back();
}

void load_plugin_path(const std::string& dirs) {
    std::stringstream in(dirs);
    std::string dir;
    while (std::getline(in, dir, ':')) {
        std::error_code ec;
        if (dir.empty() || !std::filesystem::is_directory(dir, ec)) continue;
        std::vector<std::string> files;
        for (const auto& f : std::filesystem::directory_iterator(dir, ec))
            if (f.path().extension() == ".so" && !f.is_directory(ec))
                files.push_back(std::filesystem::absolute(f.path()).string());
        std::sort(files.begin(), files.end());
        for (const auto& f : files) load_plugin(f);
    }
}

const std::vector<LoadedPlugin>& loaded_plugins() {
    return state().plugins;
}

std::string plugin_of(const std::string& name) {
    for (const auto& p : state().plugins)
        if (std::find(p.accelerators.begin(), p.accelerators.end(), name) != p.accelerators.end())
            return p.path;
    return {};
}

} // namespace accelbench
