// The commands' JSON, through nlohmann-json: each output is one object, built whole and
// written once, so a strict parser reads it (docs/app.md, "The commands' JSON").
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

namespace oph::cli {

/// A JSON object whose keys keep the order they were added in (the order the help lists).
using Json = nlohmann::ordered_json;

/// A double as JSON: the number when it is finite, null when it is NaN or infinite (JSON has
/// no such numbers). nlohmann-json would write null for them too; this says so where each
/// value is made.
inline Json json_number(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

/// `j` as text: one line (indent < 0) or indented; strings escaped by the library, and bytes
/// that are not UTF-8 (a scene name, a path) replaced by U+FFFD instead of failing.
inline std::string json_text(const Json& j, int indent = -1) {
    return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

/// Writes `j` on stdout as one line, then flushes: with --json nothing else goes there.
inline void print_json(const Json& j) {
    std::fputs((json_text(j) + "\n").c_str(), stdout);
    std::fflush(stdout);
}

}  // namespace oph::cli
