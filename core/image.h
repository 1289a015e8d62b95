#pragma once
/// RGB float images and their output through OpenImageIO (loaded on the first image written).
#include "core/math.h"

#include <string>
#include <vector>

namespace accelbench {

/// Linear RGB image, row 0 at the top.
struct Image {
    int width = 0, height = 0;
    std::vector<Vec3f> pixels;
    Image() = default;
    Image(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h), Vec3f(0.0f)) {}
    Vec3f& at(int x, int y) { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
    const Vec3f& at(int x, int y) const { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
};

/// Write by extension: .exr keeps linear floats; .png/.jpg/.tif/.ppm get sRGB-encoded 8 bits.
/// Throws UsageError for an unknown extension or a failed write.
void write_image(const std::string& path, const Image& image);

/// Write a row-major float32 array of `height` x `width` as a NumPy .npy file (version 1.0), the
/// format the report reads per-pixel heatmaps in. Throws UsageError on failure.
void write_npy(const std::string& path, const std::vector<float>& values, int width, int height);

} // namespace accelbench
