#include "support/test_support.h"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace accelbench::test {

double scale() {
    const char* s = std::getenv("ACCELBENCH_TEST_SCALE");
    if (!s || !*s) return 1.0;
    const double v = std::strtod(s, nullptr);
    return v > 0.0 ? v : 1.0;
}

size_t scaled(size_t base) {
    const double v = double(base) * scale();
    return v < 1.0 ? 1 : size_t(v);
}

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

std::string hex(float x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%a", double(x));
    return buf;
}

std::string hex(const Vec3f& v) {
    std::ostringstream out;
    out << "(" << hex(v.x) << ", " << hex(v.y) << ", " << hex(v.z) << ")";
    return out.str();
}

std::string describe(const Ray& r) {
    return "ray o=" + hex(r.origin) + " d=" + hex(r.direction) + " tmin=" + hex(r.tmin) +
           " tmax=" + hex(r.tmax) + " time=" + hex(r.time);
}

std::string describe(const Hit& h) {
    if (!h.valid()) return "miss";
    return "hit prim=" + std::to_string(h.prim) + " t=" + hex(h.t) + " u=" + hex(h.u) +
           " v=" + hex(h.v);
}

std::vector<std::string> accelerator_names(bool include_test_only) {
    std::vector<std::string> out;
    for (const auto* e : Registry::instance().entries(include_test_only)) out.push_back(e->name);
    return out;
}

AcceleratorInstance build(const std::string& spec, const PrimitiveSet& prims) {
    AcceleratorInstance inst = Registry::instance().create(spec);
    inst.accel->build(prims);
    return inst;
}

} // namespace accelbench::test
