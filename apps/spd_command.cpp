/// `accelbench spd`: a Standard Procedural Databases scene written as NFF.
#include "apps/app.h"
#include "apps/commands.h"
#include "core/errors.h"
#include "scenes/generators/spd.h"

#include <fstream>
#include <iostream>
#include <memory>

namespace accelbench::app {

Runner add_spd_command(CLI::App& app) {
    auto* cmd = app.add_subcommand("spd", "Write a Standard Procedural Databases scene as NFF");
    auto name = std::make_shared<std::string>();
    auto size = std::make_shared<int>(0);
    auto out = std::make_shared<std::string>();
    cmd->add_option("NAME", *name,
                    "balls, gears, mount, rings, teapot, tetra, tree, lattice, "
                    "shells, jacks, sombrero")
        ->required();
    cmd->add_option("--size", *size, "Size factor (default: the standard size)");
    cmd->add_option("--out", *out, "Output .nff file (default: stdout)");
    return [=] {
        const int n = *size > 0 ? *size : spd_standard_size(*name);
        const std::string text = generate_spd_nff(*name, n);
        if (out->empty()) {
            std::cout << text;
        } else {
            std::ofstream f(*out);
            if (!f) throw UsageError("cannot write '" + *out + "'");
            f << text;
        }
        return kExitOk;
    };
}

} // namespace accelbench::app
