#include "app/report/png.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>

// stb is C code compiled here as C++.  GCC 12 builds it warning-free under
// -Wall -Wextra -Wpedantic; the warnings other compilers are known to raise in
// it are silenced for the include only.  This is the only translation unit
// holding the stb implementation; its functions keep their external "C"
// linkage, so tests can build grey and alpha fixtures with the same writer.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#define STBI_ONLY_PNG
#define STBI_NO_STDIO
#define STBI_NO_LINEAR
#define STBI_NO_HDR
#define STBI_MAX_DIMENSIONS 16384
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#define STBI_WRITE_NO_STDIO
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace oph::report {

static_assert(STBI_MAX_DIMENSIONS == kMaxPngSide, "stb's own size limit matches ours");

namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

std::string size_text(std::uint64_t w, std::uint64_t h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string stb_reason() {
    const char* why = stbi_failure_reason();
    return why != nullptr ? why : "unknown error";
}

void check_image(const Image& image) {
    if (image.width <= 0 || image.height <= 0)
        fail("image has a non-positive size " + std::to_string(image.width) + "x" +
             std::to_string(image.height));
    if (image.width > kMaxPngSide || image.height > kMaxPngSide)
        fail("image size " + size_text(static_cast<std::uint64_t>(image.width),
                                       static_cast<std::uint64_t>(image.height)) +
             " exceeds " + std::to_string(kMaxPngSide) + " pixels on a side");
    const std::size_t expected = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3u;
    if (image.rgb.size() != expected)
        fail("image pixel buffer has " + std::to_string(image.rgb.size()) + " bytes, expected " +
             std::to_string(expected));
}

std::uint32_t be32(const std::uint8_t* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

// The appending sink for stbi_write_png_to_func.  stb calls it once, with the
// whole file; an allocation failure is recorded rather than thrown through C.
struct Sink {
    std::vector<std::uint8_t>* out;
    bool failed = false;
};

void append_to_sink(void* context, void* data, int size) {
    Sink& sink = *static_cast<Sink*>(context);
    if (size <= 0 || sink.failed) return;
    const auto* bytes = static_cast<const std::uint8_t*>(data);
    try {
        sink.out->insert(sink.out->end(), bytes, bytes + size);
    } catch (...) {
        sink.failed = true;
    }
}

struct StbFree {
    void operator()(stbi_uc* p) const { stbi_image_free(p); }
};

struct FileClose {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileClose>;

std::uint8_t over_white(int c, int a) {
    return static_cast<std::uint8_t>((c * a + 255 * (255 - a) + 127) / 255);
}

}  // namespace

Image make_image(int width, int height, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    Image img;
    img.width = std::max(width, 0);
    img.height = std::max(height, 0);
    img.rgb.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3u);
    for (std::size_t i = 0; i < img.rgb.size(); i += 3) {
        img.rgb[i] = r;
        img.rgb[i + 1] = g;
        img.rgb[i + 2] = b;
    }
    return img;
}

std::vector<std::uint8_t> encode_png(const Image& image, bool /*compress: see png.hpp*/) {
    check_image(image);
    std::vector<std::uint8_t> out;
    Sink sink{&out};
    // Within kMaxPngSide on a side, stb's int-sized buffers (about 3 * 16384^2
    // bytes of filtered rows at most) cannot overflow.
    const int ok = stbi_write_png_to_func(append_to_sink, &sink, image.width, image.height, 3, image.rgb.data(),
                                          image.width * 3);
    if (ok == 0) fail("stb_image_write could not encode the image (out of memory)");
    if (sink.failed) fail("out of memory collecting the encoded PNG");
    return out;
}

Image decode_png(const std::vector<std::uint8_t>& bytes) {
    if (bytes.size() < kSignature.size() || !std::equal(kSignature.begin(), kSignature.end(), bytes.begin()))
        fail("not a PNG file (bad signature)");
    if (bytes.size() > static_cast<std::size_t>(INT_MAX))
        fail("PNG file is too large (" + std::to_string(bytes.size()) + " bytes)");
    // The first chunk must be IHDR; its size is checked here, before stb sees the file.
    constexpr std::size_t kIhdrEnd = 8 + 8 + 13;
    if (bytes.size() < kIhdrEnd || be32(bytes.data() + 8) != 13u ||
        std::memcmp(bytes.data() + 12, "IHDR", 4) != 0)
        fail("PNG does not start with a well-formed IHDR chunk");
    const std::uint32_t width = be32(bytes.data() + 16), height = be32(bytes.data() + 20);
    if (width == 0 || height == 0 || width > static_cast<std::uint32_t>(kMaxPngSide) ||
        height > static_cast<std::uint32_t>(kMaxPngSide))
        fail("PNG size " + size_text(width, height) + " is outside 1.." + std::to_string(kMaxPngSide) +
             " pixels on a side");

    const auto* data = bytes.data();
    const int len = static_cast<int>(bytes.size());
    int w = 0, h = 0, channels = 0;
    if (stbi_info_from_memory(data, len, &w, &h, &channels) == 0) fail("PNG header is unusable: " + stb_reason());
    // Alpha (an alpha channel, or a palette with tRNS) is read and composited here.
    const int wanted = (channels == 2 || channels == 4) ? 4 : 3;
    int lw = 0, lh = 0, in_file = 0;
    const std::unique_ptr<stbi_uc, StbFree> px(stbi_load_from_memory(data, len, &lw, &lh, &in_file, wanted));
    if (!px) fail("PNG decode failed: " + stb_reason());
    if (lw != w || lh != h || static_cast<std::uint32_t>(w) != width || static_cast<std::uint32_t>(h) != height)
        fail("PNG decoder returned an unexpected size " +
             size_text(static_cast<std::uint64_t>(lw), static_cast<std::uint64_t>(lh)));

    Image img;
    img.width = w;
    img.height = h;
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    img.rgb.resize(pixels * 3u);
    const stbi_uc* src = px.get();
    if (wanted == 3) {
        std::copy_n(src, pixels * 3u, img.rgb.begin());
    } else {
        for (std::size_t i = 0; i < pixels; ++i) {
            const int a = src[i * 4 + 3];
            for (std::size_t k = 0; k < 3; ++k) img.rgb[i * 3 + k] = over_white(src[i * 4 + k], a);
        }
    }
    return img;
}

void write_png(const Image& image, const std::string& path, bool compress) {
    std::vector<std::uint8_t> bytes;
    try {
        bytes = encode_png(image, compress);
    } catch (const std::exception& e) {
        throw std::runtime_error("write_png: '" + path + "': " + e.what());
    }
    File f(std::fopen(path.c_str(), "wb"));
    if (!f) throw std::runtime_error("write_png: cannot open '" + path + "' for writing: " + std::strerror(errno));
    if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size())
        throw std::runtime_error("write_png: failed writing '" + path + "': " + std::strerror(errno));
    if (std::fclose(f.release()) != 0)
        throw std::runtime_error("write_png: failed writing '" + path + "': " + std::strerror(errno));
}

Image read_png(const std::string& path) {
    File f(std::fopen(path.c_str(), "rb"));
    if (!f) throw std::runtime_error("read_png: cannot open '" + path + "': " + std::strerror(errno));
    std::vector<std::uint8_t> bytes;
    std::vector<std::uint8_t> block(std::size_t{1} << 16);
    for (;;) {
        const std::size_t n = std::fread(block.data(), 1, block.size(), f.get());
        bytes.insert(bytes.end(), block.begin(), block.begin() + static_cast<std::ptrdiff_t>(n));
        if (n < block.size()) break;
    }
    if (std::ferror(f.get()) != 0)
        throw std::runtime_error("read_png: failed reading '" + path + "': " + std::strerror(errno));
    f.reset();
    try {
        return decode_png(bytes);
    } catch (const std::exception& e) {
        throw std::runtime_error("read_png: '" + path + "': " + e.what());
    }
}

}  // namespace oph::report
