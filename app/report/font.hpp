// Internal to app/report: the built-in 5x7 bitmap font's metrics and text
// helpers.  The public text functions (text_width, text_height, draw_text)
// are declared in plot.hpp and defined in font.cpp.
#pragma once

#include <string>

#include "app/report/plot.hpp"

namespace oph::report::detail {

constexpr int kGlyphW = 5;
constexpr int kGlyphH = 7;       // cap height; digits and capitals fill it
constexpr int kLineH = 9;        // with two rows of descender
constexpr int kAdvance = kGlyphW + 1;

// `text` centred horizontally on column `cx`, its top at row `y`.
void draw_text_centered(Image& img, int cx, int y, const std::string& text, Color c, int scale);

}  // namespace oph::report::detail
