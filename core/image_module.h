#pragma once
/// The C interface between core/image.cpp and the image module (core/image_oiio.cpp), which
/// core opens with dlopen on the first image written.
#include <cstddef>

extern "C" {
/// Write `width` x `height` RGB pixels to `path` (format by extension): 32-bit floats when `hdr`,
/// else sRGB-encoded bytes. Returns 0 on success; else non-zero with a message in `error`.
int accelbench_image_write(const char* path, int width, int height, int hdr, const void* pixels,
                           char* error, size_t error_size);
using accelbench_image_write_fn = decltype(&accelbench_image_write);
}

/// File name of the module, and its folder relative to the executable's in an installed tree.
#define ACCELBENCH_IMAGE_MODULE_NAME "accelbench_image_oiio.so"
#define ACCELBENCH_IMAGE_MODULE_INSTALL_DIR "../lib/accelbench"
