#include "mantafsi/render/OffscreenContext.hpp"

#include <GL/osmesa.h>

#include <cstring>
#include <memory>
#include <string>

#include "mantafsi/render/RenderError.hpp"

namespace mantafsi::render {

OffscreenContext::OffscreenContext() {
    // RGBA colour, 24-bit depth, no stencil or accumulation buffer, no shared lists.
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
    if (context_ == nullptr) {
        throw RenderError(
            "OSMesa could not create an off-screen OpenGL context (is libOSMesa installed?)");
    }
}

OffscreenContext::~OffscreenContext() {
    if (context_ != nullptr) {
        OSMesaDestroyContext(context_);
    }
}

void OffscreenContext::bind(int width, int height) {
    GLint maxW = 0;
    GLint maxH = 0;
    if (width <= 0 || height <= 0) {
        throw RenderError("off-screen buffer must have a positive size, got " +
                          std::to_string(width) + " × " + std::to_string(height));
    }
    if (width != width_ || height != height_) {
        buffer_.assign(static_cast<std::size_t>(width) * height * 4, 0);
        width_ = width;
        height_ = height;
    }
    if (OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width, height) != GL_TRUE) {
        throw RenderError("OSMesa refused a " + std::to_string(width) + " × " +
                          std::to_string(height) + " buffer");
    }
    OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &maxW);
    OSMesaGetIntegerv(OSMESA_MAX_HEIGHT, &maxH);
    if ((maxW > 0 && width > maxW) || (maxH > 0 && height > maxH)) {
        throw RenderError("OSMesa supports buffers up to " + std::to_string(maxW) + " × " +
                          std::to_string(maxH));
    }
}

Image OffscreenContext::readImage() const {
    Image img;
    img.width = width_;
    img.height = height_;
    img.rgba.resize(buffer_.size());
    const std::size_t row = static_cast<std::size_t>(width_) * 4;
    // OSMesa stores row 0 at the bottom (OSMESA_Y_UP); images store the top row first.
    for (int y = 0; y < height_; ++y) {
        std::memcpy(img.rgba.data() + static_cast<std::size_t>(y) * row,
                    buffer_.data() + static_cast<std::size_t>(height_ - 1 - y) * row, row);
    }
    return img;
}

OffscreenContext& OffscreenContext::forThisThread() {
    thread_local std::unique_ptr<OffscreenContext> context;
    if (!context) {
        context = std::make_unique<OffscreenContext>();
    }
    return *context;
}

}  // namespace mantafsi::render
