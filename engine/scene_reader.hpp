// Strict, typed reading of one TOML table: every key read is marked known, so unknown keys
// (with "did you mean ...") and wrong types are reported with the file and line.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "engine/math.hpp"

namespace oph {

/// Levenshtein distance (for "did you mean").
int edit_distance(const std::string& a, const std::string& b);

/// The closest of `candidates` to `word`, or "" when none is close.
std::string closest(const std::string& word, const std::vector<std::string>& candidates);

/// Parses a TOML file. Throws SceneError "PATH: <what> file not found" or
/// "PATH:LINE:COLUMN: TOML syntax error: ..." (`what` names the kind of file: "scene").
toml::table parse_toml_file(const std::string& path, const char* what);

/// Parses TOML text held in memory; `path` names it in messages (no file is opened). Throws
/// SceneError "PATH:LINE:COLUMN: TOML syntax error: ...".
toml::table parse_toml_text(std::string_view text, const std::string& path);

class TableReader {
public:
    /// `prefix` names the table in messages ("solver", "object[2]"); file for messages.
    TableReader(const toml::table& table, std::string prefix, std::string file);

    std::optional<double> number(const std::string& key);
    std::optional<long long> integer(const std::string& key);
    std::optional<bool> boolean(const std::string& key);
    std::optional<std::string> string(const std::string& key);
    std::optional<Vec3> vec3(const std::string& key);
    /// The value itself, marked as read (nullptr when absent): for a caller that reads a
    /// type the getters here do not (an array of strings).
    const toml::node* raw(const std::string& key) { return get(key); }
    /// A non-empty array of finite numbers.
    std::optional<std::vector<double>> numbers(const std::string& key);
    /// [x, y, z], or one number s meaning [s, s, s].
    std::optional<Vec3> vec3_or_scalar(const std::string& key);
    /// A sub-table (nullptr when absent; an error when present with another type).
    const toml::table* table(const std::string& key);
    /// An array of tables ([[key]]); empty when absent.
    std::vector<const toml::table*> tables(const std::string& key);

    /// Throws SceneError for the first key that was never read.
    void finish() const;

    /// "FILE:LINE: PREFIX.KEY = VALUE: " for a key that was read (or the table's line).
    std::string where(const std::string& key) const;
    [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
    bool has(const std::string& key) const;
    const std::string& prefix() const { return prefix_; }
    const std::string& file() const { return file_; }

    // Range checks that fail with the key, its value and the expectation.
    double require_range(const std::string& key, double v, double lo, double hi,
                         bool lo_open = false) const;
    long long require_range(const std::string& key, long long v, long long lo, long long hi) const;

private:
    const toml::node* get(const std::string& key);
    const toml::table& table_;
    std::string prefix_;
    std::string file_;
    std::set<std::string> known_;
};

}  // namespace oph
