#pragma once

#include <cstdint>
#include <vector>

#include "mantafsi/render/Image.hpp"

struct osmesa_context;

namespace mantafsi::render {

/// Largest image side the renderer accepts, pixels (named limit of every render request).
inline constexpr int kMaxImageSize = 2048;

/// An OSMesa (software, off-screen) OpenGL context with its RGBA colour buffer and a 24-bit
/// depth buffer. Needs no display and no GPU. One context belongs to one thread: create it,
/// bind and draw on the same thread; the destructor releases it. Not copyable or movable.
class OffscreenContext {
  public:
    /// Creates the context; throws RenderError if OSMesa cannot create one.
    OffscreenContext();
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    /// Makes the context current on this thread, drawing into a width × height buffer
    /// (reallocated when the size changes). Throws RenderError for sizes OSMesa refuses.
    void bind(int width, int height);

    /// The colour buffer after drawing (call glFinish first), rows top first.
    Image readImage() const;

    /// Width of the bound buffer, pixels.
    int width() const { return width_; }
    /// Height of the bound buffer, pixels.
    int height() const { return height_; }

    /// This thread's context, created on first use and destroyed when the thread ends.
    static OffscreenContext& forThisThread();

  private:
    osmesa_context* context_ = nullptr;
    std::vector<std::uint8_t> buffer_;
    int width_ = 0;
    int height_ = 0;
};

}  // namespace mantafsi::render
