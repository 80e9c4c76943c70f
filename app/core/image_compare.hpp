// Image regression: compares a rendered image with a golden one. A pixel differs when any
// channel differs by more than `tolerance` (0-255); the comparison passes when the share of
// differing pixels is at most `max_differing_share`. The diff image shows the golden in
// faded grey with differing pixels in red (brighter = larger difference).
#pragma once

#include <string>

#include "app/report/png.hpp"

namespace oph::app {

struct CompareOptions {
    int tolerance = 8;                  ///< per-channel difference allowed, in [0, 255]
    double max_differing_share = 0.001; ///< share of pixels allowed to differ, in [0, 1]
};

struct CompareResult {
    bool same_size = false;
    bool pass = false;
    long differing_pixels = 0;
    long pixels = 0;
    double differing_share = 0.0;
    int max_channel_difference = 0;
    report::Image diff;   ///< the golden's size; when the sizes differ, what the image does not cover is marked
    std::string summary;  ///< one line: "pass: 12 of 307200 pixels differ (0.0039 %), max 40"
};

/// "" or the problem with the options ("tolerance = 300: must be in [0, 255]").
std::string compare_options_problem(const CompareOptions& options);

/// Compares `actual` with `golden` (throws std::invalid_argument for bad options).
CompareResult compare_images(const report::Image& actual, const report::Image& golden, const CompareOptions& options);

}  // namespace oph::app
