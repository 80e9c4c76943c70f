// A small, dependency-free PNG encoder/decoder for experiment reports.
//
// write_png emits 8-bit RGB, non-interlaced PNGs whose zlib stream is
// compressed with a fixed-Huffman deflate (LZ77 + the RFC 1951 fixed codes),
// or with stored blocks when asked.  read_png decodes everything write_png
// writes and, beyond that, any non-interlaced 8-bit greyscale, grey+alpha,
// RGB or RGBA PNG (stored, fixed and dynamic Huffman blocks, all five row
// filters); alpha is composited onto white.  CRC-32 and Adler-32 are our own.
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

// A white (or `fill`-coloured) image of the given size.
Image make_image(int width, int height, std::uint8_t r = 255, std::uint8_t g = 255,
                 std::uint8_t b = 255);

// CRC-32 (ISO-HDLC / PNG polynomial 0xEDB88320).  Pass the previous result as
// `crc` to continue a running checksum over several buffers.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);
// Adler-32 as used by zlib; `adler` continues a running checksum.
std::uint32_t adler32(const std::uint8_t* data, std::size_t size, std::uint32_t adler = 1);

// zlib (RFC 1950) wrapping of deflate (RFC 1951).
std::vector<std::uint8_t> zlib_compress(const std::uint8_t* data, std::size_t size,
                                        bool compress = true);
// Throws std::runtime_error on malformed input, a bad Adler-32, or output
// beyond `max_output` bytes.
std::vector<std::uint8_t> zlib_decompress(const std::uint8_t* data, std::size_t size,
                                          std::size_t max_output = std::size_t{1} << 31);

// Whole PNG files in memory.  `compress = false` writes stored deflate blocks.
std::vector<std::uint8_t> encode_png(const Image& image, bool compress = true);
// Throws std::runtime_error for malformed or unsupported files.
Image decode_png(const std::vector<std::uint8_t>& bytes);

// Throws std::runtime_error naming `path` on failure (bad image, I/O error).
void write_png(const Image& image, const std::string& path, bool compress = true);
// Throws std::runtime_error naming `path` for unreadable, malformed or
// unsupported files (interlaced, palette, 16-bit, ...).
Image read_png(const std::string& path);

}  // namespace oph::report
