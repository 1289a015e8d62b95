#include "support/test_support.h"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace accelbench::test {

CommandResult run_command(const std::string& command) {
    CommandResult result;
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    if (!pipe) return result;
    std::array<char, 4096> buf;
    size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) result.output.append(buf.data(), n);
    const int status = pclose(pipe);
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return result;
}

CommandResult run_cli(const std::string& args) {
    return run_command(std::string("'") + ACCELBENCH_CLI + "' " + args);
}

std::string data_path(const std::string& relative) {
    return std::string(ACCELBENCH_TEST_DATA) + "/" + relative;
}

std::string write_temp_file(const std::string& text, const std::string& suffix) {
    static int counter = 0;
    const auto dir = std::filesystem::temp_directory_path() / "accelbench-tests";
    std::filesystem::create_directories(dir);
    std::ostringstream name;
    name << "t" << ::getpid() << "_" << counter++ << suffix;
    const auto path = dir / name.str();
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
}

Material diffuse(Vec3f color, float kd) {
    Material m;
    m.color = color;
    m.kd = kd;
    return m;
}

void add_floor(Scene& scene, float s, uint32_t mat) {
    scene.prims.add_triangle({-s, 0, -s}, {s, 0, -s}, {s, 0, s}, mat);
    scene.prims.add_triangle({-s, 0, -s}, {s, 0, s}, {-s, 0, s}, mat);
}

} // namespace accelbench::test
