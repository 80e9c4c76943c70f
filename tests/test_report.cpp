// The report PNG writer/reader and the plot renderer (app/report).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/report/plot.hpp"
#include "app/report/png.hpp"

namespace rep = oph::report;

namespace {

// Independent, bit-at-a-time CRC-32 (no table) to check the library's chunks.
std::uint32_t bitwise_crc32(const std::uint8_t* data, std::size_t size) {
    std::uint32_t crc = 0xFFFFFFFFu;
    for (std::size_t i = 0; i < size; ++i) {
        crc ^= data[i];
        for (int b = 0; b < 8; ++b) {
            const std::uint32_t mask = 0u - (crc & 1u);
            crc = (crc >> 1) ^ (0xEDB88320u & mask);
        }
    }
    return ~crc;
}

std::uint32_t be32(const std::vector<std::uint8_t>& v, std::size_t at) {
    return (std::uint32_t{v[at]} << 24) | (std::uint32_t{v[at + 1]} << 16) | (std::uint32_t{v[at + 2]} << 8) |
           std::uint32_t{v[at + 3]};
}

std::vector<std::uint8_t> file_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "oph_report_" + name; }

rep::Image noise_image(int w, int h, unsigned seed) {
    rep::Image img = rep::make_image(w, h);
    std::mt19937 rng(seed);
    for (std::size_t i = 0; i < img.rgb.size(); ++i) {
        // mix noise with smooth regions so both literals and matches occur
        const std::size_t px = i / 3;
        const int x = static_cast<int>(px % static_cast<std::size_t>(w));
        const int y = static_cast<int>(px / static_cast<std::size_t>(w));
        img.rgb[i] = ((x / 16 + y / 16) % 3 == 0) ? static_cast<std::uint8_t>(rng())
                                                  : static_cast<std::uint8_t>((x * 3 + y * 5 + static_cast<int>(i % 3) * 70) & 0xFF);
    }
    return img;
}

struct Chunk {
    std::string type;
    std::uint32_t length = 0;
    std::size_t offset = 0;  // of the length field
};

std::vector<Chunk> chunks_of(const std::vector<std::uint8_t>& bytes) {
    std::vector<Chunk> out;
    std::size_t pos = 8;
    while (pos + 12 <= bytes.size()) {
        Chunk c;
        c.offset = pos;
        c.length = be32(bytes, pos);
        c.type.assign(bytes.begin() + static_cast<std::ptrdiff_t>(pos + 4), bytes.begin() + static_cast<std::ptrdiff_t>(pos + 8));
        out.push_back(c);
        pos += 12u + c.length;
    }
    EXPECT_EQ(pos, bytes.size()) << "chunks do not tile the file";
    return out;
}

double luminance(const rep::Image& img, int x, int y) {
    const std::uint8_t* p = img.rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) +
                                              static_cast<std::size_t>(x)) * 3u;
    return (p[0] + p[1] + p[2]) / 3.0;
}

// Darkest pixel in the (2r+1)^2 neighbourhood of (x, y).
double darkest_near(const rep::Image& img, double x, double y, int r = 1) {
    double best = 255.0;
    const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
    for (int j = cy - r; j <= cy + r; ++j)
        for (int i = cx - r; i <= cx + r; ++i)
            if (i >= 0 && j >= 0 && i < img.width && j < img.height) best = std::min(best, luminance(img, i, j));
    return best;
}

}  // namespace

// ------------------------------------------------------------------- PNG

TEST(PngChecksum, KnownValues) {
    const std::string digits = "123456789";
    const auto* d = reinterpret_cast<const std::uint8_t*>(digits.data());
    EXPECT_EQ(rep::crc32(d, digits.size()), 0xCBF43926u);
    EXPECT_EQ(bitwise_crc32(d, digits.size()), 0xCBF43926u);
    const std::string wiki = "Wikipedia";
    EXPECT_EQ(rep::adler32(reinterpret_cast<const std::uint8_t*>(wiki.data()), wiki.size()), 0x11E60398u);
    EXPECT_EQ(rep::crc32(nullptr, 0), 0u);
    EXPECT_EQ(rep::adler32(nullptr, 0), 1u);
}

TEST(PngChecksum, RunningChecksumsMatchOneShot) {
    std::vector<std::uint8_t> data(100000);
    std::mt19937 rng(7);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    const std::uint32_t crc_once = rep::crc32(data.data(), data.size());
    const std::uint32_t adler_once = rep::adler32(data.data(), data.size());
    EXPECT_EQ(crc_once, bitwise_crc32(data.data(), data.size()));
    std::uint32_t crc = 0, adler = 1;
    for (std::size_t at = 0; at < data.size(); at += 9973) {
        const std::size_t n = std::min<std::size_t>(9973, data.size() - at);
        crc = rep::crc32(data.data() + at, n, crc);
        adler = rep::adler32(data.data() + at, n, adler);
    }
    EXPECT_EQ(crc, crc_once);
    EXPECT_EQ(adler, adler_once);
    // all-0xFF bytes stress the Adler-32 overflow handling
    std::vector<std::uint8_t> ones(1 << 20, 0xFF);
    std::uint32_t a = 1, b = 0;
    for (std::uint8_t v : ones) {
        a = (a + v) % 65521u;
        b = (b + a) % 65521u;
    }
    EXPECT_EQ(rep::adler32(ones.data(), ones.size()), (b << 16) | a);
}

TEST(PngZlib, RoundTripsStoredAndCompressed) {
    std::mt19937 rng(3);
    std::vector<std::vector<std::uint8_t>> inputs;
    inputs.push_back({});
    inputs.push_back({42});
    inputs.push_back(std::vector<std::uint8_t>(70000, 0));         // > one stored block, long runs
    std::vector<std::uint8_t> random(150000);
    for (auto& b : random) b = static_cast<std::uint8_t>(rng());
    inputs.push_back(random);
    std::string text;
    for (int i = 0; i < 2000; ++i) text += "force " + std::to_string(i % 37) + " N; ";
    inputs.emplace_back(text.begin(), text.end());
    for (const auto& in : inputs) {
        for (bool compress : {false, true}) {
            const auto z = rep::zlib_compress(in.data(), in.size(), compress);
            EXPECT_EQ(rep::zlib_decompress(z.data(), z.size()), in) << "size " << in.size() << " compress " << compress;
        }
    }
    const auto z = rep::zlib_compress(inputs[4].data(), inputs[4].size(), true);
    EXPECT_LT(z.size(), inputs[4].size() / 4) << "repetitive text should compress";
}

TEST(PngZlib, DecodesDynamicHuffmanFromReferenceZlib) {
    // zlib.compress(b"".join(b"%d," % (i * i % 97) for i in range(300)), 9) from CPython's zlib:
    // a dynamic-Huffman block (BTYPE 10).
    const std::vector<std::uint8_t> z = {
        0x78, 0xda, 0xed, 0x90, 0xdb, 0x8d, 0xc5, 0x20, 0x0c, 0x05, 0x1b, 0x9a, 0x8f, 0xd8, 0x06, 0x03,
        0xfd, 0x37, 0xb6, 0x03, 0x25, 0xec, 0xf7, 0x95, 0x22, 0x94, 0x84, 0xf3, 0xfe, 0x08, 0x06, 0x87,
        0x68, 0x72, 0x52, 0xcd, 0x38, 0xf4, 0x60, 0x07, 0x45, 0x0e, 0xc6, 0x62, 0x25, 0x49, 0x05, 0x9d,
        0x1c, 0x11, 0xc5, 0xfa, 0x88, 0x64, 0x16, 0x47, 0xb4, 0x5c, 0x05, 0x7c, 0x1f, 0xcc, 0x8f, 0x4d,
        0x4f, 0x72, 0xb1, 0x37, 0x73, 0x90, 0xc9, 0x56, 0x4d, 0xa9, 0x49, 0x04, 0xbb, 0x69, 0x19, 0x9b,
        0x4a, 0x42, 0x24, 0xa7, 0xd8, 0x93, 0x75, 0x58, 0x9e, 0xf5, 0x9e, 0xf7, 0xe9, 0x4f, 0xaf, 0xfa,
        0x82, 0x84, 0x4a, 0x90, 0x26, 0x39, 0x9e, 0x90, 0x72, 0x8a, 0x2a, 0xad, 0x81, 0x36, 0x9a, 0x69,
        0xb9, 0xaf, 0xb9, 0x11, 0x6e, 0x90, 0x78, 0xa1, 0xfa, 0x06, 0x34, 0xa6, 0x61, 0x8d, 0x6c, 0xf0,
        0x7e, 0x25, 0xf2, 0xd6, 0xb1, 0x94, 0xd5, 0xea, 0x96, 0xb4, 0xaa, 0x85, 0xeb, 0x95, 0x77, 0x82,
        0xe3, 0x16, 0xc1, 0xf7, 0xdb, 0xe4, 0xb7, 0xc9, 0xff, 0x37, 0xf9, 0x03, 0xa4, 0xc6, 0xa4, 0xf5
    };
    std::string expected;
    for (int i = 0; i < 300; ++i) expected += std::to_string(i * i % 97) + ",";
    ASSERT_GE(z.size(), 3u);
    EXPECT_EQ((z[2] >> 1) & 3, 2) << "fixture should be a dynamic block";
    const auto out = rep::zlib_decompress(z.data(), z.size());
    EXPECT_EQ(std::string(out.begin(), out.end()), expected);
}

TEST(PngZlib, RejectsCorruptStreams) {
    std::vector<std::uint8_t> data(1000, 5);
    auto z = rep::zlib_compress(data.data(), data.size(), true);
    auto bad_adler = z;
    bad_adler.back() ^= 1u;
    EXPECT_THROW(rep::zlib_decompress(bad_adler.data(), bad_adler.size()), std::runtime_error);
    auto truncated = z;
    truncated.resize(z.size() / 2);
    EXPECT_THROW(rep::zlib_decompress(truncated.data(), truncated.size()), std::runtime_error);
    std::vector<std::uint8_t> bad_header = z;
    bad_header[1] ^= 1u;
    EXPECT_THROW(rep::zlib_decompress(bad_header.data(), bad_header.size()), std::runtime_error);
}

TEST(PngRoundTrip, OddSizesAreIdentical) {
    const std::vector<std::pair<int, int>> sizes = {{1, 1}, {3, 7}, {7, 3}, {640, 480}};
    unsigned seed = 1;
    for (const auto& [w, h] : sizes) {
        const rep::Image img = noise_image(w, h, seed++);
        for (bool compress : {true, false}) {
            const std::string path = temp_path("rt_" + std::to_string(w) + "x" + std::to_string(h) +
                                               (compress ? "_z.png" : "_s.png"));
            rep::write_png(img, path, compress);
            const rep::Image back = rep::read_png(path);
            EXPECT_EQ(back.width, w);
            EXPECT_EQ(back.height, h);
            EXPECT_TRUE(back.rgb == img.rgb) << w << "x" << h << " compress " << compress;
        }
    }
}

TEST(PngFile, SignatureChunksAndCrcs) {
    const rep::Image img = noise_image(3, 7, 11);
    for (bool compress : {true, false}) {
        const std::string path = temp_path(compress ? "chunks_z.png" : "chunks_s.png");
        rep::write_png(img, path, compress);
        const std::vector<std::uint8_t> bytes = file_bytes(path);
        ASSERT_GE(bytes.size(), 8u + 3u * 12u);
        const std::vector<std::uint8_t> signature = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A};
        EXPECT_TRUE(std::equal(signature.begin(), signature.end(), bytes.begin()));
        const std::vector<Chunk> chunks = chunks_of(bytes);
        ASSERT_GE(chunks.size(), 3u);
        EXPECT_EQ(chunks.front().type, "IHDR");
        EXPECT_EQ(chunks.front().length, 13u);
        EXPECT_EQ(chunks.back().type, "IEND");
        EXPECT_EQ(chunks.back().length, 0u);
        bool has_idat = false;
        for (const Chunk& c : chunks) {
            has_idat |= c.type == "IDAT";
            const std::uint32_t stored = be32(bytes, c.offset + 8 + c.length);
            EXPECT_EQ(stored, bitwise_crc32(bytes.data() + c.offset + 4, c.length + 4u)) << c.type;
        }
        EXPECT_TRUE(has_idat);
        // IHDR: 3 x 7, bit depth 8, colour type 2 (RGB), no interlace
        EXPECT_EQ(be32(bytes, 16), 3u);
        EXPECT_EQ(be32(bytes, 20), 7u);
        EXPECT_EQ(bytes[24], 8);
        EXPECT_EQ(bytes[25], 2);
        EXPECT_EQ(bytes[28], 0);
    }
}

TEST(PngFile, CompressionShrinksFlatImages) {
    const rep::Image img = rep::make_image(640, 480, 250, 250, 250);
    const auto stored = rep::encode_png(img, false);
    const auto packed = rep::encode_png(img, true);
    EXPECT_GT(stored.size(), 640u * 480u * 3u);
    EXPECT_LT(packed.size(), 20000u);
    EXPECT_TRUE(rep::decode_png(packed).rgb == img.rgb);
}

TEST(PngFile, ReadsGreyAndAlphaVariants) {
    // Build a 2x2 RGBA PNG by hand (filter 1 = Sub on the second row) and a grey one.
    auto chunk = [](std::vector<std::uint8_t>& out, const std::string& type, const std::vector<std::uint8_t>& data) {
        const auto n = static_cast<std::uint32_t>(data.size());
        for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(n >> s));
        std::vector<std::uint8_t> body(type.begin(), type.end());
        body.insert(body.end(), data.begin(), data.end());
        out.insert(out.end(), body.begin(), body.end());
        const std::uint32_t crc = bitwise_crc32(body.data(), body.size());
        for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(crc >> s));
    };
    auto png = [&](int colour_type, const std::vector<std::uint8_t>& raw) {
        std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
        chunk(out, "IHDR", {0, 0, 0, 2, 0, 0, 0, 2, 8, static_cast<std::uint8_t>(colour_type), 0, 0, 0});
        chunk(out, "IDAT", rep::zlib_compress(raw.data(), raw.size(), true));
        chunk(out, "IEND", {});
        return out;
    };
    // RGBA: opaque red, transparent (-> white), half-alpha black, opaque blue via Sub
    const std::vector<std::uint8_t> rgba = {0, 255, 0, 0, 255, 0, 0, 0, 0,
                                            1, 0, 0, 0, 128, 0, 0, 255, 127};
    const rep::Image a = rep::decode_png(png(6, rgba));
    ASSERT_EQ(a.width, 2);
    const std::vector<std::uint8_t> expect_a = {255, 0, 0, 255, 255, 255, 127, 127, 127, 0, 0, 255};
    EXPECT_TRUE(a.rgb == expect_a);
    const std::vector<std::uint8_t> grey = {0, 10, 20, 2, 5, 5};  // second row: Up
    const rep::Image g = rep::decode_png(png(0, grey));
    const std::vector<std::uint8_t> expect_g = {10, 10, 10, 20, 20, 20, 15, 15, 15, 25, 25, 25};
    EXPECT_TRUE(g.rgb == expect_g);
}

TEST(PngFile, ErrorsNameThePath) {
    const std::string missing = temp_path("does_not_exist/x.png");
    try {
        rep::write_png(rep::make_image(2, 2), missing);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    }
    try {
        (void)rep::read_png(missing);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    }
    const std::string not_png = temp_path("not_a_png.png");
    { std::ofstream(not_png) << "hello, this is text"; }
    try {
        (void)rep::read_png(not_png);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(not_png), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("signature"), std::string::npos) << e.what();
    }
    // a flipped bit inside IDAT is caught by the chunk CRC
    auto bytes = rep::encode_png(noise_image(5, 5, 2));
    bytes[8 + 25 + 8 + 3] ^= 0x10u;
    EXPECT_THROW((void)rep::decode_png(bytes), std::runtime_error);
    // empty or inconsistent images are refused
    EXPECT_THROW(rep::write_png(rep::Image{}, temp_path("empty.png")), std::runtime_error);
    rep::Image wrong = rep::make_image(4, 4);
    wrong.rgb.pop_back();
    EXPECT_THROW(rep::write_png(wrong, temp_path("wrong.png")), std::runtime_error);
}

TEST(PngFile, CorruptDataThrowsOrDecodesNeverCrashes) {
    // Flip bits inside IDAT and fix the CRC, so the inflater sees the damage.
    const std::vector<std::uint8_t> good = rep::encode_png(noise_image(23, 17, 9));
    const std::vector<Chunk> chunks = chunks_of(good);
    ASSERT_EQ(chunks[1].type, "IDAT");
    const std::size_t at = chunks[1].offset, n = chunks[1].length;
    std::mt19937 rng(12);
    int threw = 0;
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<std::uint8_t> bad = good;
        const int flips = 1 + trial % 4;
        for (int f = 0; f < flips; ++f)
            bad[at + 8 + rng() % n] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        const std::uint32_t crc = bitwise_crc32(bad.data() + at + 4, n + 4);
        for (int s = 0; s < 4; ++s) bad[at + 8 + n + static_cast<std::size_t>(s)] = static_cast<std::uint8_t>(crc >> (24 - 8 * s));
        try {
            const rep::Image img = rep::decode_png(bad);
            EXPECT_EQ(img.rgb.size(), 23u * 17u * 3u);
        } catch (const std::runtime_error&) {
            ++threw;
        }
    }
    EXPECT_GT(threw, 250) << "Adler-32 and stream checks should catch nearly all damage";
    // truncations at every length
    for (std::size_t len = 0; len < good.size(); len += 7) {
        const std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(len));
        EXPECT_THROW((void)rep::decode_png(cut), std::runtime_error) << len;
    }
}

// ------------------------------------------------------------------ plots

TEST(PlotTicks, NiceValuesAndLabels) {
    const std::vector<double> t = rep::nice_ticks(0.0, 1.0, 5);
    ASSERT_EQ(t.size(), 6u);
    for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], 0.2 * static_cast<double>(i), 1e-12);
    const std::vector<double> t2 = rep::nice_ticks(-3.7, 12.2, 7);
    ASSERT_GE(t2.size(), 2u);
    const double step = t2[1] - t2[0];
    EXPECT_NEAR(step, 2.5, 1e-12);
    EXPECT_EQ(rep::format_tick(0.0, 0.2), "0");
    EXPECT_EQ(rep::format_tick(-1e-17, 0.2), "0");
    EXPECT_EQ(rep::format_tick(0.6000000000000001, 0.2), "0.6");
    EXPECT_EQ(rep::format_tick(-0.25, 0.25), "-0.25");
    EXPECT_EQ(rep::format_tick(15.0, 5.0), "15");
    EXPECT_EQ(rep::format_tick(2e6, 5e5), "2e6");
    EXPECT_EQ(rep::format_tick(2.5e6, 5e5), "2.5e6");
    EXPECT_EQ(rep::format_tick(3e-6, 1e-6), "3e-6");
    EXPECT_TRUE(rep::nice_ticks(1.0, 1.0, 5).size() == 1u);
    EXPECT_TRUE(rep::nice_ticks(std::nan(""), 1.0, 5).empty());
}

TEST(PlotMapping, IdentityLineFollowsTheDiagonal) {
    rep::PlotSpec spec;
    spec.title = "y = x";
    rep::Series s;
    s.color = {0, 0, 0};
    for (int i = 0; i <= 100; ++i) {
        s.x.push_back(i / 100.0);
        s.y.push_back(i / 100.0);
    }
    spec.series.push_back(s);
    const rep::PlotLayout L = rep::compute_layout(spec);
    EXPECT_DOUBLE_EQ(L.x.lo, 0.0);
    EXPECT_DOUBLE_EQ(L.x.hi, 1.0);
    EXPECT_DOUBLE_EQ(L.y.lo, 0.0);
    EXPECT_DOUBLE_EQ(L.y.hi, 1.0);
    EXPECT_DOUBLE_EQ(L.x_to_px(0.0), L.left);
    EXPECT_DOUBLE_EQ(L.x_to_px(1.0), L.right);
    EXPECT_DOUBLE_EQ(L.y_to_px(0.0), L.bottom);
    EXPECT_DOUBLE_EQ(L.y_to_px(1.0), L.top);
    const rep::Image img = rep::render_plot(spec);
    ASSERT_EQ(img.width, spec.width);
    ASSERT_EQ(img.height, spec.height);
    for (int i = 3; i <= 97; ++i) {
        const double t = i / 100.0;
        EXPECT_LT(darkest_near(img, L.x_to_px(t), L.y_to_px(t)), 60.0) << "t = " << t;
        // the anti-diagonal's lower-right half stays light (grid lines are light grey)
        if (t > 0.6) {
            EXPECT_GT(darkest_near(img, L.x_to_px(t), L.y_to_px(1.0 - t)), 180.0) << "t = " << t;
        }
    }
}

TEST(PlotMapping, LogAxisSpacesDecadesEqually) {
    rep::PlotSpec spec;
    spec.log_y = true;
    rep::Series s;
    s.color = {0, 0, 0};
    s.line = false;
    s.markers = true;
    s.x = {1.0, 2.0, 3.0};
    s.y = {10.0, 100.0, 1000.0};
    spec.series.push_back(s);
    const rep::PlotLayout L = rep::compute_layout(spec);
    const double p10 = L.y_to_px(10.0), p100 = L.y_to_px(100.0), p1000 = L.y_to_px(1000.0);
    EXPECT_GT(p10 - p100, 20.0);  // larger values are higher up (smaller row)
    EXPECT_NEAR(p10 - p100, p100 - p1000, 1e-9);
    EXPECT_DOUBLE_EQ(L.y.lo, 10.0);
    EXPECT_DOUBLE_EQ(L.y.hi, 1000.0);
    ASSERT_EQ(L.y.major.size(), 3u);
    EXPECT_EQ(L.y.labels[0], "10");
    EXPECT_EQ(L.y.labels[2], "1000");
    EXPECT_FALSE(L.y.minor.empty());
    EXPECT_TRUE(std::isnan(L.y_to_px(0.0)));
    EXPECT_TRUE(std::isnan(L.y_to_px(-5.0)));
    const rep::Image img = rep::render_plot(spec);
    for (std::size_t i = 0; i < s.x.size(); ++i)
        EXPECT_LT(darkest_near(img, L.x_to_px(s.x[i]), L.y_to_px(s.y[i])), 60.0) << i;

    // log-log with many decades labels a subset of decades
    rep::PlotSpec wide;
    wide.log_x = wide.log_y = true;
    rep::Series w;
    w.x = {1e-9, 1e3};
    w.y = {1e-12, 1e12};
    wide.series.push_back(w);
    const rep::PlotLayout WL = rep::compute_layout(wide);
    EXPECT_LE(WL.y.major.size(), 9u);
    EXPECT_GE(WL.y.major.size(), 3u);
    EXPECT_EQ(WL.y.labels.front(), "1e-12");
    EXPECT_NO_THROW((void)rep::render_plot(wide));
}

TEST(PlotRobust, EmptyNanAndDegenerateInputsRender) {
    rep::PlotSpec empty;
    const rep::Image e = rep::render_plot(empty);
    EXPECT_EQ(e.width, 900);
    EXPECT_EQ(e.height, 500);
    EXPECT_EQ(e.rgb.size(), 900u * 500u * 3u);

    rep::PlotSpec nan_spec;
    nan_spec.title = "NaNs";
    rep::Series s;
    s.label = "with gaps";
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    s.x = {0.0, 1.0, nan, 3.0, 4.0, inf, 6.0};
    s.y = {1.0, nan, 2.0, 3.0, -inf, 5.0, 4.0};
    s.markers = true;
    nan_spec.series.push_back(s);
    rep::Series all_nan;
    all_nan.label = "all NaN";
    all_nan.x = {nan, nan};
    all_nan.y = {nan, nan};
    nan_spec.series.push_back(all_nan);
    rep::Series mismatched;
    mismatched.x = {1.0, 2.0, 3.0};
    mismatched.y = {1.0};
    nan_spec.series.push_back(mismatched);
    rep::Series empty_series;
    empty_series.label = "empty";
    nan_spec.series.push_back(empty_series);
    const rep::PlotLayout L = rep::compute_layout(nan_spec);
    EXPECT_LE(L.x.lo, 0.0);
    EXPECT_GE(L.x.hi, 6.0);
    EXPECT_NO_THROW((void)rep::render_plot(nan_spec));
    nan_spec.log_x = nan_spec.log_y = true;  // zeros and negatives are skipped on log axes
    EXPECT_NO_THROW((void)rep::render_plot(nan_spec));

    rep::PlotSpec single;  // one point: zero range on both axes
    rep::Series one;
    one.x = {5.0};
    one.y = {-2.0};
    single.series.push_back(one);
    const rep::PlotLayout SL = rep::compute_layout(single);
    EXPECT_LT(SL.x.lo, 5.0);
    EXPECT_GT(SL.x.hi, 5.0);
    EXPECT_LT(SL.y.lo, -2.0);
    EXPECT_GT(SL.y.hi, -2.0);
    const rep::Image si = rep::render_plot(single);
    EXPECT_LT(darkest_near(si, SL.x_to_px(5.0), SL.y_to_px(-2.0)), 200.0) << "isolated point drawn as a dot";
    single.series[0].y = {0.0};
    single.series[0].x = {0.0};
    EXPECT_NO_THROW((void)rep::render_plot(single));
    single.log_y = true;  // nothing positive on the log axis
    EXPECT_NO_THROW((void)rep::render_plot(single));

    rep::PlotSpec fixed;  // fixed ranges clip far-away data; degenerate fixed range is padded
    fixed.x_range = rep::AxisRange{0.0, 1.0};
    fixed.y_range = rep::AxisRange{2.0, 2.0};
    rep::Series far;
    far.x = {-1e300, 0.5, 1e300};
    far.y = {1e300, 2.0, -1e300};
    fixed.series.push_back(far);
    const rep::PlotLayout FL = rep::compute_layout(fixed);
    EXPECT_DOUBLE_EQ(FL.x.lo, 0.0);
    EXPECT_DOUBLE_EQ(FL.x.hi, 1.0);
    EXPECT_LT(FL.y.lo, FL.y.hi);
    EXPECT_NO_THROW((void)rep::render_plot(fixed));

    rep::PlotSpec tiny;  // absurdly small canvas still produces an image
    tiny.width = 3;
    tiny.height = 2;
    tiny.title = "a long title that cannot fit";
    tiny.series.push_back(s);
    const rep::Image ti = rep::render_plot(tiny);
    EXPECT_GT(ti.width, 0);
    EXPECT_EQ(ti.rgb.size(), static_cast<std::size_t>(ti.width) * static_cast<std::size_t>(ti.height) * 3u);
}

TEST(PlotLegend, BestPositionAvoidsTheData) {
    // Data hugging the top edge: the legend should go to a bottom corner.
    rep::PlotSpec spec;
    rep::Series s{"top", {0.0, 1.0, 2.0}, {0.95, 1.0, 0.95}, {0, 0, 0}};
    rep::Series floor_series{"", {0.0, 2.0}, {0.0, 0.0}, {0, 0, 0}};  // unlabelled: sets the range
    spec.series = {s, floor_series};
    const rep::PlotLayout L = rep::compute_layout(spec);
    const rep::Image img = rep::render_plot(spec);
    // rows holding the legend's grey (150) border: a run of 30+ such pixels
    auto border_rows = [&](int y0, int y1) {
        int rows = 0;
        for (int y = y0; y <= y1; ++y) {
            int run = 0, longest = 0;
            for (int x = L.left; x <= L.right; ++x) {
                run = luminance(img, x, y) == 150.0 ? run + 1 : 0;
                longest = std::max(longest, run);
            }
            rows += longest >= 30;
        }
        return rows;
    };
    const int mid = (L.top + L.bottom) / 2;
    EXPECT_EQ(border_rows(L.top, mid - 1), 0);
    EXPECT_EQ(border_rows(mid, L.bottom), 2);  // the box's top and bottom edges
}

TEST(PlotText, FontDrawsInk) {
    EXPECT_EQ(rep::text_width("", 2), 0);
    EXPECT_EQ(rep::text_width("ab", 1), 11);
    EXPECT_EQ(rep::text_height(2), 18);  // 7 rows + 2 of descender
    for (char c = 33; c < 127; ++c) {
        rep::Image img = rep::make_image(8, 8);
        rep::draw_text(img, 1, 0, std::string(1, c), {0, 0, 0}, 1);
        int ink = 0;
        for (std::uint8_t v : img.rgb) ink += v == 0;
        EXPECT_GT(ink, 0) << "glyph '" << c << "' is blank";
    }
    rep::Image vert = rep::make_image(12, 20);
    rep::draw_text(vert, 0, 0, "gy", {0, 0, 0}, 1, true);
    int ink = 0, outside = 0;
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 12; ++x) {
            const bool dark = luminance(vert, x, y) < 1.0;
            ink += dark;
            outside += dark && (x >= 9 || y >= 11);
        }
    EXPECT_GT(ink, 0);
    EXPECT_EQ(outside, 0) << "vertical text stays inside its 9 x 11 box";
}

TEST(PlotStack, PanelsStackAndPad) {
    const rep::Image a = rep::make_image(3, 2, 10, 10, 10);
    const rep::Image b = rep::make_image(5, 4, 20, 20, 20);
    const rep::Image v = rep::stack_vertically({a, b});
    EXPECT_EQ(v.width, 5);
    EXPECT_EQ(v.height, 6);
    EXPECT_EQ(luminance(v, 0, 0), 255.0);  // padding
    EXPECT_EQ(luminance(v, 1, 0), 10.0);   // a, centred
    EXPECT_EQ(luminance(v, 4, 1), 255.0);
    EXPECT_EQ(luminance(v, 0, 2), 20.0);   // b
    const rep::Image h = rep::stack_horizontally({a, b});
    EXPECT_EQ(h.width, 8);
    EXPECT_EQ(h.height, 4);
    EXPECT_EQ(luminance(h, 2, 3), 255.0);
    EXPECT_EQ(luminance(h, 3, 3), 20.0);
    const rep::Image none = rep::stack_vertically({});
    EXPECT_EQ(none.width, 0);
    EXPECT_EQ(none.height, 0);
}

TEST(PlotPareto, NonDominatedPointsSortedByX) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const std::vector<double> time = {1.0, 2.0, 3.0, 2.5, 4.0, 0.5, nan, 5.0};
    const std::vector<double> err = {0.5, 0.2, 0.3, 0.1, 0.05, 0.9, 0.0, 0.05};
    const std::vector<std::size_t> front = rep::pareto_front(time, err);
    EXPECT_EQ(front, (std::vector<std::size_t>{5, 0, 1, 3, 4}));
}

TEST(PlotFigure, PaperStyleFigureSavesAndReadsBack) {
    // Force on top, positions below, and an error-vs-time scatter with a Pareto front.
    rep::PlotSpec force;
    force.title = "Contact force";
    force.x_label = "time (s)";
    force.y_label = "force (N)";
    force.height = 320;
    rep::Series fz{"f_z device", {}, {}, rep::palette(0)};
    rep::Series fref{"f_z reference", {}, {}, rep::palette(1)};
    rep::PlotSpec pos;
    pos.x_label = "time (s)";
    pos.y_label = "position (mm)";
    pos.height = 320;
    pos.legend = rep::LegendPosition::BottomRight;
    rep::Series proxy{"proxy", {}, {}, rep::palette(2)};
    rep::Series tool{"tool", {}, {}, rep::palette(3)};
    for (int i = 0; i <= 2000; ++i) {
        const double t = i * 0.001;
        const double depth = std::max(0.0, std::sin(3.1 * t) * 4.0 - 1.0);
        fz.x.push_back(t);
        fz.y.push_back(0.8 * depth + 0.05 * std::sin(90.0 * t));
        fref.x.push_back(t);
        fref.y.push_back(0.8 * depth);
        proxy.x.push_back(t);
        proxy.y.push_back(-std::min(depth, 1.5));
        tool.x.push_back(t);
        tool.y.push_back(-depth);
    }
    force.series = {fz, fref};
    pos.series = {proxy, tool};
    const rep::Image figure = rep::stack_vertically({rep::render_plot(force), rep::render_plot(pos)});
    const std::string fig_path = temp_path("figure_force_position.png");
    rep::write_png(figure, fig_path);
    EXPECT_TRUE(rep::read_png(fig_path).rgb == figure.rgb);

    rep::PlotSpec scatter;
    scatter.title = "Error vs. time per step";
    scatter.x_label = "time per step (us)";
    scatter.y_label = "max error (mm)";
    scatter.log_x = scatter.log_y = true;
    rep::Series pts{"configurations", {}, {}, rep::palette(0), false, true};
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 80; ++i) {
        const double t = std::pow(10.0, 0.5 + 2.5 * u(rng));
        pts.x.push_back(t);
        pts.y.push_back(30.0 / t * std::pow(10.0, 1.5 * u(rng)));
    }
    rep::Series front{"Pareto front", {}, {}, rep::palette(3), true, true};
    for (std::size_t i : rep::pareto_front(pts.x, pts.y)) {
        front.x.push_back(pts.x[i]);
        front.y.push_back(pts.y[i]);
    }
    front.marker_radius = 2.0;
    scatter.series = {pts, front};
    const std::string sc_path = temp_path("scatter_pareto.png");
    rep::save_plot(scatter, sc_path);
    const rep::Image sc = rep::read_png(sc_path);
    EXPECT_TRUE(sc.rgb == rep::render_plot(scatter).rgb);
    std::printf("sample plots: %s %s\n", fig_path.c_str(), sc_path.c_str());
}
