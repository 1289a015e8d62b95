#include "core/image.h"

#include "core/errors.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>

namespace accelbench {

static float srgb_encode(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

void write_image(const std::string& path, const Image& image) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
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
        ok = out->open(path, spec) &&
             out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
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

} // namespace accelbench
