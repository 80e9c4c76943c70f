// An offscreen GL 3.3 core context through OSMesa (llvmpipe), for snapshots: no display,
// no window system, and libGL is never loaded (this links libOSMesa alone). Renders into a
// 4x multisampled framebuffer and reads back 8-bit RGB, rows top to bottom.
#pragma once

#include <cstdint>
#include <vector>

namespace oph::render {

class OffscreenContext {
public:
    /// Creates and makes current a width x height core-profile context (1..8192 pixels a
    /// side). Throws std::runtime_error naming the size or what OSMesa refused.
    OffscreenContext(int width_px, int height_px);
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    int width() const { return width_; }
    int height() const { return height_; }
    /// Binds the multisampled framebuffer: draw after this.
    void begin_frame();
    /// Resolves the samples and returns RGB bytes, rows top to bottom (3 per pixel).
    std::vector<std::uint8_t> finish_frame();

private:
    int width_ = 0, height_ = 0;
    void* context_ = nullptr;          ///< OSMesaContext
    std::vector<std::uint8_t> buffer_; ///< OSMesa's RGBA colour buffer
    unsigned fbo_ = 0, color_ = 0, depth_ = 0;
};

}  // namespace oph::render
