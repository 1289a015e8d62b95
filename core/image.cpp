#include "core/image.h"

#include "core/errors.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>

namespace accelbench {

static float srgb_encode(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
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
    auto out = OIIO::ImageOutput::create(path);
    if (!out) throw UsageError("cannot write image '" + path + "': " + OIIO::geterror());
    const size_t n = size_t(image.width) * size_t(image.height);
    bool ok;
    if (hdr) {
        OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT);
        ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    } else {
        std::vector<uint8_t> bytes(3 * n);
        for (size_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c)
                bytes[3 * i + size_t(c)] =
                    uint8_t(std::lround(255.0f * srgb_encode(image.pixels[i][c])));
        OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
        spec.attribute("oiio:ColorSpace", "sRGB");
        ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    }
    const std::string err = ok ? std::string() : out->geterror();
    out->close();
    if (!ok) throw UsageError("cannot write image '" + path + "': " + err);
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
