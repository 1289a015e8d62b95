#include "core/image.h"

#include "core/errors.h"
#include "core/image_module.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

namespace accelbench {

static float srgb_encode(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

/// The image module's writer, opened on first use: $ACCELBENCH_IMAGE_MODULE if set (and then only
/// that), else ACCELBENCH_IMAGE_MODULE_INSTALL_DIR beside the executable (an installed tree), else
/// the build tree's module. Throws UsageError naming every place it looked.
static accelbench_image_write_fn image_writer() {
    static std::once_flag once;
    static accelbench_image_write_fn fn = nullptr;
    static std::string failure;
    std::call_once(once, [] {
        std::vector<std::string> candidates;
        std::error_code ec;
        if (const char* env = std::getenv("ACCELBENCH_IMAGE_MODULE"); env && *env) {
            candidates.push_back(env);
        } else {
            const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
            if (!ec)
                candidates.push_back((exe.parent_path() / ACCELBENCH_IMAGE_MODULE_INSTALL_DIR /
                                      ACCELBENCH_IMAGE_MODULE_NAME)
                                         .lexically_normal()
                                         .string());
#ifdef ACCELBENCH_IMAGE_MODULE_BUILD_PATH
            candidates.push_back(ACCELBENCH_IMAGE_MODULE_BUILD_PATH);
#endif
        }
        std::string tried;
        const auto reject = [&tried](const std::string& c, const std::string& why) {
            tried += (tried.empty() ? "" : ", ") + c + " (" + why + ")";
        };
        for (const std::string& c : candidates) {
            if (!std::filesystem::exists(c, ec)) {
                reject(c, "absent");
                continue;
            }
            void* handle = dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (!handle) {
                const char* why = dlerror();
                reject(c, why ? why : "dlopen failed");
                continue;
            }
            fn = reinterpret_cast<accelbench_image_write_fn>(
                dlsym(handle, "accelbench_image_write"));
            if (fn) return;
            reject(c, "no accelbench_image_write");
        }
        failure = "the image module " ACCELBENCH_IMAGE_MODULE_NAME
                  " (OpenImageIO) could not be loaded; tried " +
                  tried + " (set ACCELBENCH_IMAGE_MODULE to its path)";
    });
    if (!fn) throw UsageError(failure);
    return fn;
}

void write_image(const std::string& path, const Image& image) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    const bool hdr = ext == ".exr" || ext == ".hdr";
    const bool ldr = ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" ||
                     ext == ".tiff" || ext == ".ppm" || ext == ".bmp";
    if (!hdr && !ldr)
        throw UsageError("cannot write image '" + path +
                         "': unknown extension (use .png, .exr, .jpg, .tif, .ppm, .hdr)");
    const accelbench_image_write_fn write = image_writer();
    const size_t n = size_t(image.width) * size_t(image.height);
    char error[1024] = "";
    int rc;
    if (hdr) {
        rc = write(path.c_str(), image.width, image.height, 1, image.pixels.data(), error,
                   sizeof error);
    } else {
        std::vector<uint8_t> bytes(3 * n);
        for (size_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c)
                bytes[3 * i + size_t(c)] =
                    uint8_t(std::lround(255.0f * srgb_encode(image.pixels[i][c])));
        rc = write(path.c_str(), image.width, image.height, 0, bytes.data(), error, sizeof error);
    }
    if (rc != 0) throw UsageError("cannot write image '" + path + "': " + error);
}

void write_npy(const std::string& path, const std::vector<float>& values, int width, int height) {
    if (values.size() != size_t(width) * size_t(height))
        throw UsageError("write_npy: " + std::to_string(values.size()) + " values for a " +
                         std::to_string(width) + "x" + std::to_string(height) + " array");
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                         std::to_string(height) + ", " + std::to_string(width) + "), }";
    // Magic (6) + version (2) + length (2) + header, padded with spaces to a multiple of 64.
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::ofstream out(path, std::ios::binary);
    if (!out) throw UsageError("cannot write '" + path + "'");
    out.write("\x93NUMPY\x01\x00", 8);
    const uint16_t len = uint16_t(header.size());
    const char len_bytes[2] = {char(len & 0xff), char(len >> 8)};
    out.write(len_bytes, 2);
    out.write(header.data(), std::streamsize(header.size()));
    out.write(reinterpret_cast<const char*>(values.data()),
              std::streamsize(values.size() * sizeof(float)));
    if (!out) throw UsageError("failed writing '" + path + "'");
}

} // namespace accelbench
