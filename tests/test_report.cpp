// The report PNG writer/reader (app/report/png, on stb) and the plot renderer.
#include <gtest/gtest.h>

#include <unistd.h>

#include <stb/stb_image_write.h>  // declarations only: the implementation lives in app/report/png.cpp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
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

std::uint32_t be32(const std::vector<std::uint8_t>& v, std::size_t at) {
    return (std::uint32_t{v[at]} << 24) | (std::uint32_t{v[at + 1]} << 16) | (std::uint32_t{v[at + 2]} << 8) |
           std::uint32_t{v[at + 3]};
}

void put_be32(std::vector<std::uint8_t>& v, std::size_t at, std::uint32_t value) {
    for (std::size_t k = 0; k < 4; ++k) v[at + k] = static_cast<std::uint8_t>(value >> (24 - 8 * k));
}

std::vector<std::uint8_t> file_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void save_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// per process: another user's run may have left its files in /tmp (sticky: not ours to replace)
std::string temp_path(const std::string& name) {
    return ::testing::TempDir() + "oph_report_" + std::to_string(::getpid()) + "_" + name;
}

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

// A PNG of `components` 8-bit channels per pixel (1 grey, 2 grey+alpha, 3 RGB,
// 4 RGBA) written by stb_image_write, the encoder's own library.
std::vector<std::uint8_t> stb_png(int w, int h, int components, const std::vector<std::uint8_t>& pixels) {
    EXPECT_EQ(pixels.size(), static_cast<std::size_t>(w * h * components));
    std::vector<std::uint8_t> out;
    auto append = [](void* context, void* data, int size) {
        auto* bytes = static_cast<std::vector<std::uint8_t>*>(context);
        const auto* p = static_cast<const std::uint8_t*>(data);
        bytes->insert(bytes->end(), p, p + size);
    };
    EXPECT_NE(stbi_write_png_to_func(append, &out, w, h, components, pixels.data(), w * components), 0);
    return out;
}

// The documented alpha compositing onto white, with the decoder's rounding.
std::uint8_t over_white(int c, int a) { return static_cast<std::uint8_t>((c * a + 255 * (255 - a) + 127) / 255); }

// Offsets of the IHDR fields in a PNG file (signature, length, "IHDR", data).
constexpr std::size_t kWidthAt = 16, kHeightAt = 20, kDepthAt = 24, kColourAt = 25, kInterlaceAt = 28;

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

std::string error_of(const std::vector<std::uint8_t>& bytes) {
    try {
        (void)rep::decode_png(bytes);
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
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

TEST(PngRoundTrip, OddSizesAreIdentical) {
    const std::vector<std::pair<int, int>> sizes = {{1, 1}, {3, 7}, {7, 3}, {640, 480}, {rep::kMaxPngSide, 2},
                                                    {1, rep::kMaxPngSide}};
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

TEST(PngFile, SignatureAndHeader) {
    const rep::Image img = noise_image(3, 7, 11);
    const std::string path = temp_path("header.png");
    rep::write_png(img, path);
    const std::vector<std::uint8_t> bytes = file_bytes(path);
    EXPECT_TRUE(bytes == rep::encode_png(img));
    ASSERT_GE(bytes.size(), 8u + 3u * 12u);
    const std::vector<std::uint8_t> signature = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A};
    EXPECT_TRUE(std::equal(signature.begin(), signature.end(), bytes.begin()));
    const std::vector<Chunk> chunks = chunks_of(bytes);
    ASSERT_GE(chunks.size(), 3u);
    EXPECT_EQ(chunks.front().type, "IHDR");
    EXPECT_EQ(chunks.front().length, 13u);
    EXPECT_EQ(chunks.back().type, "IEND");
    EXPECT_EQ(chunks.back().length, 0u);
    EXPECT_TRUE(std::any_of(chunks.begin(), chunks.end(), [](const Chunk& c) { return c.type == "IDAT"; }));
    // IHDR: 3 x 7, bit depth 8, colour type 2 (RGB), no interlace
    EXPECT_EQ(be32(bytes, kWidthAt), 3u);
    EXPECT_EQ(be32(bytes, kHeightAt), 7u);
    EXPECT_EQ(bytes[kDepthAt], 8);
    EXPECT_EQ(bytes[kColourAt], 2);
    EXPECT_EQ(bytes[kInterlaceAt], 0);
}

TEST(PngFile, CompressFlagIsIgnoredAndFlatImagesShrink) {
    // stb always compresses; compress = false is accepted for compatibility.
    const rep::Image img = rep::make_image(640, 480, 250, 250, 250);
    const auto unflagged = rep::encode_png(img, false);
    const auto packed = rep::encode_png(img, true);
    EXPECT_TRUE(unflagged == packed);
    EXPECT_LT(packed.size(), 20000u);
    EXPECT_TRUE(rep::decode_png(packed).rgb == img.rgb);
}

TEST(PngFile, ReadsGreyAndAlphaVariants) {
    // RGBA: opaque red, transparent (-> white), half-alpha black, opaque blue
    const std::vector<std::uint8_t> rgba = {255, 0, 0, 255, 0, 0, 0, 0, 0, 0, 0, 128, 0, 0, 255, 255};
    const rep::Image a = rep::decode_png(stb_png(2, 2, 4, rgba));
    ASSERT_EQ(a.width, 2);
    ASSERT_EQ(a.height, 2);
    const std::vector<std::uint8_t> expect_a = {255, 0, 0, 255, 255, 255, 127, 127, 127, 0, 0, 255};
    EXPECT_TRUE(a.rgb == expect_a);

    const std::vector<std::uint8_t> grey = {10, 20, 15, 25};
    const std::string grey_path = temp_path("grey.png");
    save_bytes(grey_path, stb_png(2, 2, 1, grey));
    const rep::Image g = rep::read_png(grey_path);
    const std::vector<std::uint8_t> expect_g = {10, 10, 10, 20, 20, 20, 15, 15, 15, 25, 25, 25};
    EXPECT_TRUE(g.rgb == expect_g);

    // Grey + alpha over every (grey, alpha) pair: the exact rounding of the
    // compositing onto white, which snapshot goldens depend on.
    std::vector<std::uint8_t> ga;
    for (int alpha = 0; alpha < 256; ++alpha)
        for (int c = 0; c < 256; ++c) {
            ga.push_back(static_cast<std::uint8_t>(c));
            ga.push_back(static_cast<std::uint8_t>(alpha));
        }
    const rep::Image gai = rep::decode_png(stb_png(256, 256, 2, ga));
    ASSERT_EQ(gai.rgb.size(), 256u * 256u * 3u);
    int wrong = 0;
    for (int alpha = 0; alpha < 256; ++alpha)
        for (int c = 0; c < 256; ++c) {
            const std::size_t at = (static_cast<std::size_t>(alpha) * 256u + static_cast<std::size_t>(c)) * 3u;
            const std::uint8_t want = over_white(c, alpha);
            wrong += gai.rgb[at] != want || gai.rgb[at + 1] != want || gai.rgb[at + 2] != want;
        }
    EXPECT_EQ(wrong, 0);
    EXPECT_EQ(over_white(0, 128), 127);
    EXPECT_EQ(over_white(200, 100), 233);
    EXPECT_EQ(over_white(0, 0), 255);
    EXPECT_EQ(over_white(17, 255), 17);

    // RGB written by stb reads back as it is, as does RGBA with opaque alpha.
    const rep::Image noise = noise_image(9, 5, 4);
    EXPECT_TRUE(rep::decode_png(stb_png(9, 5, 3, noise.rgb)).rgb == noise.rgb);
    std::vector<std::uint8_t> opaque;
    for (std::size_t i = 0; i < noise.rgb.size(); i += 3) {
        opaque.insert(opaque.end(), noise.rgb.begin() + static_cast<std::ptrdiff_t>(i),
                      noise.rgb.begin() + static_cast<std::ptrdiff_t>(i + 3));
        opaque.push_back(255);
    }
    EXPECT_TRUE(rep::decode_png(stb_png(9, 5, 4, opaque)).rgb == noise.rgb);
}

TEST(PngFile, Reads16BitAndInterlacedFiles) {
    // stb_image checks no chunk CRCs, so IHDR can be patched in place: an 8-bit
    // grey+alpha row has the bytes and filter step (2) of a 16-bit grey row, and
    // 8-bit RGBA those (4) of 16-bit grey+alpha.  16-bit samples keep their high byte.
    const std::vector<std::uint8_t> ga = {0, 255, 100, 1, 200, 128, 255, 0, 7, 99, 42, 42};
    std::vector<std::uint8_t> g16 = stb_png(3, 2, 2, ga);
    ASSERT_EQ(g16[kColourAt], 4);
    g16[kDepthAt] = 16;
    g16[kColourAt] = 0;
    const rep::Image g = rep::decode_png(g16);
    ASSERT_EQ(g.width, 3);
    ASSERT_EQ(g.height, 2);
    for (std::size_t i = 0; i < 6; ++i)
        for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(g.rgb[i * 3 + k], ga[i * 2]) << "pixel " << i;

    const std::vector<std::uint8_t> rgba = {200, 9, 100, 3, 50, 0, 255, 255};
    std::vector<std::uint8_t> ga16 = stb_png(2, 1, 4, rgba);
    ga16[kDepthAt] = 16;
    ga16[kColourAt] = 4;
    const rep::Image a = rep::decode_png(ga16);
    ASSERT_EQ(a.width, 2);
    const std::vector<std::uint8_t> expect_a = {over_white(200, 100), over_white(200, 100), over_white(200, 100),
                                                50, 50, 50};
    EXPECT_TRUE(a.rgb == expect_a);

    // One pixel: the Adam7 interlaced data is the same bytes as the plain data.
    const std::vector<std::uint8_t> one = {12, 34, 56};
    std::vector<std::uint8_t> interlaced = stb_png(1, 1, 3, one);
    interlaced[kInterlaceAt] = 1;
    EXPECT_TRUE(rep::decode_png(interlaced).rgb == one);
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
    // a damaged zlib header: the path and stb's reason
    auto bytes = rep::encode_png(noise_image(5, 5, 2));
    const std::vector<Chunk> chunks = chunks_of(bytes);
    ASSERT_EQ(chunks[1].type, "IDAT");
    bytes[chunks[1].offset + 8] ^= 0x0Fu;  // CMF: compression method no longer deflate
    const std::string bad_zlib = temp_path("bad_zlib.png");
    save_bytes(bad_zlib, bytes);
    try {
        (void)rep::read_png(bad_zlib);
        FAIL() << "expected an exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(bad_zlib), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("zlib"), std::string::npos) << e.what();
    }
    // empty or inconsistent images are refused
    EXPECT_THROW(rep::write_png(rep::Image{}, temp_path("empty.png")), std::runtime_error);
    rep::Image wrong = rep::make_image(4, 4);
    wrong.rgb.pop_back();
    EXPECT_THROW(rep::write_png(wrong, temp_path("wrong.png")), std::runtime_error);
}

TEST(PngFile, RefusesAbsurdSizesBeforeAllocating) {
    const std::vector<std::uint8_t> good = rep::encode_png(noise_image(4, 3, 5));
    const std::uint32_t over = rep::kMaxPngSide + 1u;
    const std::vector<std::pair<std::uint32_t, std::uint32_t>> sizes = {
        {over, 3}, {4, over}, {0x7FFFFFFFu, 0x7FFFFFFFu}, {0xFFFFFFFFu, 1}, {0, 3}, {4, 0}};
    for (const auto& [w, h] : sizes) {
        std::vector<std::uint8_t> bytes = good;
        put_be32(bytes, kWidthAt, w);
        put_be32(bytes, kHeightAt, h);
        const std::string why = error_of(bytes);
        EXPECT_NE(why.find(std::to_string(w) + "x" + std::to_string(h)), std::string::npos) << why;
        EXPECT_NE(why.find(std::to_string(rep::kMaxPngSide)), std::string::npos) << why;
    }
    // a file that does not start with IHDR, or with a short one
    std::vector<std::uint8_t> bytes = good;
    bytes[12] = 'X';
    EXPECT_NE(error_of(bytes).find("IHDR"), std::string::npos);
    bytes = good;
    put_be32(bytes, 8, 12);
    EXPECT_NE(error_of(bytes).find("IHDR"), std::string::npos);
    // the writer keeps to the same limit, so what it writes reads back
    EXPECT_THROW((void)rep::encode_png(rep::make_image(rep::kMaxPngSide + 1, 1)), std::runtime_error);
    EXPECT_THROW((void)rep::encode_png(rep::make_image(1, rep::kMaxPngSide + 1)), std::runtime_error);
}

TEST(PngFile, CorruptDataThrowsOrDecodesNeverCrashes) {
    // stb_image checks neither chunk CRCs nor the zlib Adler-32: damage inside
    // IDAT either breaks the deflate stream or filters (and throws) or decodes
    // into wrong pixels of the right size.  Never anything else.
    const std::vector<std::uint8_t> good = rep::encode_png(noise_image(23, 17, 9));
    const std::vector<Chunk> chunks = chunks_of(good);
    ASSERT_EQ(chunks.size(), 3u);
    ASSERT_EQ(chunks[1].type, "IDAT");
    const std::size_t at = chunks[1].offset, n = chunks[1].length;
    std::mt19937 rng(12);
    int threw = 0, decoded = 0;
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<std::uint8_t> bad = good;
        const int flips = 1 + trial % 4;
        for (int f = 0; f < flips; ++f)
            bad[at + 8 + rng() % n] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        try {
            const rep::Image img = rep::decode_png(bad);
            EXPECT_EQ(img.width, 23);
            EXPECT_EQ(img.height, 17);
            EXPECT_EQ(img.rgb.size(), 23u * 17u * 3u);
            ++decoded;
        } catch (const std::runtime_error&) {
            ++threw;
        }
    }
    EXPECT_GT(threw, 0) << "deflate and filter checks should catch some of the damage";
    std::printf("IDAT bit flips: %d of 300 threw, %d decoded\n", threw, decoded);
    // bytes overwritten anywhere, header and chunk framing included
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<std::uint8_t> bad = good;
        const int hits = 1 + trial % 8;
        for (int f = 0; f < hits; ++f) bad[rng() % bad.size()] = static_cast<std::uint8_t>(rng());
        try {
            const rep::Image img = rep::decode_png(bad);
            EXPECT_GT(img.width, 0);
            EXPECT_GT(img.height, 0);
            EXPECT_EQ(img.rgb.size(),
                      static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3u);
        } catch (const std::runtime_error&) {
        }
    }
    // truncations at every length; stb stops at the IEND type and never reads
    // IEND's CRC, so only cuts inside those last four bytes may still decode
    const rep::Image whole = rep::decode_png(good);
    for (std::size_t len = 0; len < good.size(); ++len) {
        const std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(len));
        if (len < good.size() - 4) {
            EXPECT_THROW((void)rep::decode_png(cut), std::runtime_error) << len;
        } else {
            try {
                EXPECT_TRUE(rep::decode_png(cut).rgb == whole.rgb) << len;
            } catch (const std::runtime_error&) {
            }
        }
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
