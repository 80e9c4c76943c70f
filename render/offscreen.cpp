#include "render/offscreen.hpp"

#include <stdexcept>
#include <string>

#include "render/gl.hpp"
#include <GL/osmesa.h>

namespace oph::render {

OffscreenContext::OffscreenContext(int w, int h) : width_(w), height_(h) {
    if (w < 1 || h < 1 || w > 8192 || h > 8192)
        throw std::runtime_error("offscreen: size " + std::to_string(w) + "x" + std::to_string(h) +
                                 ": each side must be in [1, 8192] pixels");
    const int attribs[] = {OSMESA_FORMAT,           OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                           OSMESA_PROFILE,          OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                           OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx) throw std::runtime_error("offscreen: OSMesa refused a GL 3.3 core context (is libosmesa6 installed?)");
    context_ = ctx;
    buffer_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4, 0);
    if (!OSMesaMakeCurrent(ctx, buffer_.data(), GL_UNSIGNED_BYTE, w, h)) {
        OSMesaDestroyContext(ctx);
        context_ = nullptr;
        throw std::runtime_error("offscreen: OSMesaMakeCurrent failed for " + std::to_string(w) + "x" + std::to_string(h));
    }
    glGenRenderbuffers(1, &color_);
    glBindRenderbuffer(GL_RENDERBUFFER, color_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, 4, GL_RGBA8, w, h);
    glGenRenderbuffers(1, &depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, 4, GL_DEPTH_COMPONENT24, w, h);
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        OSMesaDestroyContext(ctx);
        context_ = nullptr;
        throw std::runtime_error("offscreen: the 4x multisampled framebuffer is incomplete");
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

OffscreenContext::~OffscreenContext() {
    if (!context_) return;
    glDeleteFramebuffers(1, &fbo_);
    const unsigned rb[] = {color_, depth_};
    glDeleteRenderbuffers(2, rb);
    OSMesaDestroyContext(static_cast<OSMesaContext>(context_));
}

void OffscreenContext::begin_frame() { glBindFramebuffer(GL_FRAMEBUFFER, fbo_); }

std::vector<std::uint8_t> OffscreenContext::finish_frame() {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glFinish();
    // OSMesa's buffer is bottom row first (Y up) and RGBA
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3);
    for (int y = 0; y < height_; ++y) {
        const std::uint8_t* src = buffer_.data() + static_cast<std::size_t>(height_ - 1 - y) * static_cast<std::size_t>(width_) * 4;
        std::uint8_t* dst = rgb.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) * 3;
        for (int x = 0; x < width_; ++x) {
            dst[3 * x] = src[4 * x];
            dst[3 * x + 1] = src[4 * x + 1];
            dst[3 * x + 2] = src[4 * x + 2];
        }
    }
    return rgb;
}

}  // namespace oph::render
