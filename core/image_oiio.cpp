/// The image writer as a module of its own: OpenImageIO (and the ~250 shared libraries Debian's
/// build of it pulls in) is loaded only when an image is written, by core/image.cpp through
/// dlopen, so commands that write no image start without it (issue 19, start-up).
#include "core/image_module.h"

#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <string>

namespace {

void set_error(char* error, size_t size, const std::string& message) {
    if (error && size > 0) std::snprintf(error, size, "%s", message.c_str());
}

} // namespace

extern "C" int accelbench_image_write(const char* path, int width, int height, int hdr,
                                      const void* pixels, char* error, size_t error_size) {
    try {
        auto out = OIIO::ImageOutput::create(path);
        if (!out) {
            set_error(error, error_size, OIIO::geterror());
            return 1;
        }
        const OIIO::TypeDesc type = hdr ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
        OIIO::ImageSpec spec(width, height, 3, type);
        if (!hdr) spec.attribute("oiio:ColorSpace", "sRGB");
        const bool ok = out->open(path, spec) && out->write_image(type, pixels);
        const std::string err = ok ? std::string() : out->geterror();
        out->close();
        if (!ok) {
            set_error(error, error_size, err);
            return 1;
        }
        return 0;
    } catch (const std::exception& e) {
        set_error(error, error_size, e.what());
        return 1;
    }
}
