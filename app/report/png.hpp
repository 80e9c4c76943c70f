// PNG files for experiment reports, on top of stb (Debian's libstb-dev,
// header-only: the implementation is compiled into app/report/png.cpp alone).
//
// Writing (stb_image_write): 8-bit RGB, non-interlaced, zlib-compressed at
// stb's default level with a per-row adaptive filter.  Images are limited to
// kMaxPngSide pixels on a side, the same limit the reader applies, so every
// file written here reads back bit-identically.
//
// Reading (stb_image): whatever stb_image decodes from a PNG: greyscale,
// grey+alpha, RGB, RGBA and palette images at bit depths 1 to 16, interlaced
// (Adam7) or not.  The result is always 8-bit RGB:
//   * grey is replicated into R, G and B;
//   * 16-bit samples keep their high byte (stb's conversion, no rounding);
//   * an alpha channel, or a palette's tRNS alpha, is composited onto white:
//     out = (c * a + 255 * (255 - a) + 127) / 255 in integers;
//   * a tRNS colour key on a grey or RGB image is ignored (the pixels stay
//     opaque), as are gamma, colour-profile and text chunks.
// stb_image does not verify chunk CRCs or the zlib Adler-32, so damage that
// still inflates to enough bytes decodes into wrong pixels instead of
// throwing.  Damage that breaks the structure (signature, IHDR, chunk
// framing, deflate codes, too little image data) throws std::runtime_error,
// except that a file cut inside IEND's CRC still decodes (stb stops reading at
// the IEND type).  Corrupt input never crashes the decoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace oph::report {

// 8-bit RGB image, rows top to bottom, 3 bytes per pixel, no row padding.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;
};

// The largest width or height encode_png writes and decode_png accepts.
inline constexpr int kMaxPngSide = 16384;

// A white (or `fill`-coloured) image of the given size.
Image make_image(int width, int height, std::uint8_t r = 255, std::uint8_t g = 255,
                 std::uint8_t b = 255);

// Whole PNG files in memory.  `compress` is kept for source compatibility and
// ignored: stb always compresses (its level is a process-wide global, which is
// not changed here so that concurrent encoders stay safe).  Throws
// std::runtime_error for an empty or inconsistent image, one larger than
// kMaxPngSide on a side, or an encoder failure.
std::vector<std::uint8_t> encode_png(const Image& image, bool compress = true);
// Throws std::runtime_error for malformed or unsupported input (see above),
// and for images larger than kMaxPngSide on a side, before allocating them.
Image decode_png(const std::vector<std::uint8_t>& bytes);

// Throws std::runtime_error naming `path` on failure (bad image, I/O error).
// `compress` is ignored, as for encode_png.
void write_png(const Image& image, const std::string& path, bool compress = true);
// Throws std::runtime_error naming `path` and what went wrong for unreadable,
// malformed or unsupported files.
Image read_png(const std::string& path);

}  // namespace oph::report
