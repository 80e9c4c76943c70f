// The golden-image comparison (app/core/image_compare) and the snapshot command's
// --compare exit status and diff image.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "app/core/image_compare.hpp"
#include "app/report/png.hpp"

namespace {

using oph::app::CompareOptions;
using oph::app::compare_images;
using oph::report::Image;

Image gradient(int w, int h) {
    Image img = oph::report::make_image(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t k = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x));
            img.rgb[k] = static_cast<std::uint8_t>(x % 256);
            img.rgb[k + 1] = static_cast<std::uint8_t>(y % 256);
            img.rgb[k + 2] = static_cast<std::uint8_t>((x + y) % 200);
        }
    return img;
}

// adds `delta` to the green channel of a square region (clamped to 255)
void shift_region(Image& img, int x0, int y0, int size, int delta) {
    for (int y = y0; y < y0 + size; ++y)
        for (int x = x0; x < x0 + size; ++x) {
            std::uint8_t& g = img.rgb[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(x)) + 1];
            g = static_cast<std::uint8_t>(std::min(255, g + delta));
        }
}

std::uint8_t red_at(const Image& img, int x, int y) {
    return img.rgb[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(x))];
}
std::uint8_t green_at(const Image& img, int x, int y) {
    return img.rgb[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(x)) + 1];
}

TEST(RenderCompare, IdenticalImagesPass) {
    const Image a = gradient(200, 100);
    const auto r = compare_images(a, a, CompareOptions{0, 0.0});
    EXPECT_TRUE(r.pass);
    EXPECT_EQ(r.differing_pixels, 0);
    EXPECT_EQ(r.pixels, 20000);
    EXPECT_EQ(r.max_channel_difference, 0);
}

TEST(RenderCompare, ChangedRegionBeyondToleranceFailsAndIsMarkedInTheDiff) {
    const Image golden = gradient(200, 100);
    Image actual = golden;
    shift_region(actual, 50, 30, 20, 40);  // 400 pixels, +40 in green (all below 255 - 40 there)
    const auto r = compare_images(actual, golden, CompareOptions{8, 0.001});
    EXPECT_FALSE(r.pass);
    EXPECT_EQ(r.differing_pixels, 400);
    EXPECT_DOUBLE_EQ(r.differing_share, 400.0 / 20000.0);
    EXPECT_EQ(r.max_channel_difference, 40);
    ASSERT_EQ(r.diff.width, 200);
    // inside: red 128 + 40, no green; outside: grey
    EXPECT_EQ(red_at(r.diff, 55, 35), 168);
    EXPECT_EQ(green_at(r.diff, 55, 35), 0);
    EXPECT_EQ(red_at(r.diff, 10, 10), green_at(r.diff, 10, 10));
    EXPECT_GE(green_at(r.diff, 10, 10), 160);
    // the same change passes when that share of pixels is allowed
    EXPECT_TRUE(compare_images(actual, golden, CompareOptions{8, 0.02}).pass);
    EXPECT_FALSE(compare_images(actual, golden, CompareOptions{8, 0.0199}).pass);
}

TEST(RenderCompare, DifferencesWithinTheToleranceDoNotCount) {
    const Image golden = gradient(64, 64);
    Image actual = golden;
    shift_region(actual, 0, 0, 64, 8);  // every pixel +8 in green (gradient green <= 63)
    const auto within = compare_images(actual, golden, CompareOptions{8, 0.0});
    EXPECT_TRUE(within.pass);
    EXPECT_EQ(within.max_channel_difference, 8);
    const auto beyond = compare_images(actual, golden, CompareOptions{7, 0.0});
    EXPECT_FALSE(beyond.pass);
    EXPECT_EQ(beyond.differing_pixels, 64 * 64);
}

TEST(RenderCompare, SizeMismatchFailsAndBadOptionsAreRejected) {
    const auto r = compare_images(gradient(10, 10), gradient(10, 11), CompareOptions{});
    EXPECT_FALSE(r.pass);
    EXPECT_FALSE(r.same_size);
    EXPECT_NE(r.summary.find("10x10"), std::string::npos);
    // the diff has the golden's size: the covered 10x10 matches (grey), the row below is red
    ASSERT_EQ(r.diff.width, 10);
    ASSERT_EQ(r.diff.height, 11);
    EXPECT_EQ(r.differing_pixels, 10);
    EXPECT_EQ(red_at(r.diff, 3, 10), 255);
    EXPECT_EQ(green_at(r.diff, 3, 10), 0);
    EXPECT_GT(green_at(r.diff, 3, 5), 150);
    EXPECT_THROW(compare_images(gradient(4, 4), gradient(4, 4), CompareOptions{256, 0.0}), std::invalid_argument);
    EXPECT_THROW(compare_images(gradient(4, 4), gradient(4, 4), CompareOptions{0, 1.5}), std::invalid_argument);
}

int run(const std::string& cmd) {
    const int s = std::system((cmd + " > /dev/null 2>&1").c_str());
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
}

// The command a lab's CI would run: the image equals its own golden (exit 0); a golden with
// a changed region fails with exit 3 and writes the diff image.
TEST(RenderCompare, SnapshotCommandExitsNonZeroBeyondToleranceAndWritesTheDiff) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("oph_render_compare_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string cli = OPH_CLI_PATH;
    const std::string base = cli + " snapshot --scene paper-box --steps 5 --size 160x120 ";
    const fs::path golden = dir / "golden.png", out = dir / "out.png", diff = dir / "diff.png";
    ASSERT_EQ(run(base + "--out " + golden.string()), 0);
    EXPECT_EQ(run(base + "--out " + out.string() + " --compare " + golden.string() + " --tolerance 0 --max-differing-share 0"), 0);

    Image changed = oph::report::read_png(golden.string());
    shift_region(changed, 40, 30, 30, 120);  // 900 of 19200 pixels: 4.7 %
    oph::report::write_png(changed, golden.string());
    fs::remove(diff);
    EXPECT_EQ(run(base + "--out " + out.string() + " --compare " + golden.string() + " --diff " + diff.string()), 3);
    ASSERT_TRUE(fs::exists(diff));
    const Image d = oph::report::read_png(diff.string());
    EXPECT_EQ(d.width, 160);
    EXPECT_GE(red_at(d, 50, 40), 128 + 9);  // marked: 128 + a difference beyond the tolerance
    EXPECT_EQ(green_at(d, 50, 40), 0);
    // a generous share lets the same difference pass
    EXPECT_EQ(run(base + "--out " + out.string() + " --compare " + golden.string() + " --max-differing-share 0.05"), 0);
    // and bad options are usage errors
    EXPECT_EQ(run(base + "--out " + out.string() + " --compare " + golden.string() + " --tolerance 300"), 2);
    EXPECT_EQ(run(base + "--out " + out.string() + " --size 10x10"), 2);
    EXPECT_EQ(run(base + "--out " + out.string() + " --show elbows"), 2);
    // comparison options without --compare are usage errors, not silently ignored
    for (const std::string& o : {std::string(" --tolerance 4"), std::string(" --max-differing-share 0.1"), " --diff " + diff.string()})
        EXPECT_EQ(run(base + "--out " + out.string() + o), 2) << o;
    // a golden of another size fails and still writes the diff it names
    fs::remove(diff);
    EXPECT_EQ(run(cli + " snapshot --scene paper-box --steps 5 --size 160x100 --out " + out.string() + " --compare " +
                  golden.string() + " --diff " + diff.string()), 3);
    ASSERT_TRUE(fs::exists(diff));
    const Image sized = oph::report::read_png(diff.string());
    EXPECT_EQ(sized.width, 160);
    EXPECT_EQ(sized.height, 120);          // the golden's size
    EXPECT_EQ(red_at(sized, 10, 110), 255);  // rows 100-119 are not covered: marked
    fs::remove_all(dir);
}

}  // namespace
