#include "engine/scene_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "engine/scenes.hpp"

namespace oph {

namespace {

[[noreturn]] void syntax_error(const std::string& path, const toml::parse_error& e) {
    std::ostringstream o;
    o << path << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw SceneError(o.str());
}

}  // namespace

toml::table parse_toml_file(const std::string& path, const char* what) {
    if (!std::filesystem::exists(path)) throw SceneError(path + ": " + what + " file not found");
    try {
        return toml::parse_file(path);
    } catch (const toml::parse_error& e) {
        syntax_error(path, e);
    }
}

toml::table parse_toml_text(std::string_view text, const std::string& path) {
    try {
        return toml::parse(text, path);
    } catch (const toml::parse_error& e) {
        syntax_error(path, e);
    }
}

int edit_distance(const std::string& a, const std::string& b) {
    std::vector<int> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
    for (std::size_t i = 1; i <= a.size(); ++i) {
        int diag = row[0];
        row[0] = static_cast<int>(i);
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const int up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
    std::string best;
    int best_d = 1 << 30;
    for (const std::string& c : candidates) {
        const int d = edit_distance(word, c);
        if (d < best_d) {
            best_d = d;
            best = c;
        }
    }
    const int allowed = std::max<int>(2, static_cast<int>(word.size()) / 3);
    return best_d <= allowed ? best : "";
}

TableReader::TableReader(const toml::table& table, std::string prefix, std::string file)
    : table_(table), prefix_(std::move(prefix)), file_(std::move(file)) {}

namespace {

std::string line_of(const toml::source_region& r) {
    std::string s;  // (not ":" + to_string: GCC 12 warns falsely, -Wrestrict)
    if (r.begin.line > 0) {
        s.push_back(':');
        s.append(std::to_string(r.begin.line));
    }
    return s;
}

std::string value_text(const toml::node& n) {
    std::ostringstream o;
    if (const auto* s = n.as_string()) {
        o << "'" << s->get() << "'";
    } else if (const auto* f = n.as_floating_point()) {
        o << f->get();
    } else if (const auto* i = n.as_integer()) {
        o << i->get();
    } else if (const auto* b = n.as_boolean()) {
        o << (b->get() ? "true" : "false");
    } else if (n.is_table()) {
        o << "(a table)";
    } else if (n.is_array_of_tables()) {
        o << "(an array of tables)";
    } else if (const auto* a = n.as_array()) {
        o << "[";
        for (std::size_t k = 0; k < a->size(); ++k) o << (k ? ", " : "") << value_text(*a->get(k));
        o << "]";
    } else {
        o << "(a date or time)";
    }
    return o.str();
}

const char* type_name(const toml::node& n) {
    switch (n.type()) {
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a number";
        case toml::node_type::boolean: return "a boolean";
        case toml::node_type::array: return "an array";
        case toml::node_type::table: return "a table";
        default: return "a date or time";
    }
}

}  // namespace

bool TableReader::has(const std::string& key) const { return table_.contains(key); }

std::string TableReader::where(const std::string& key) const {
    const std::string full = prefix_.empty() ? key : prefix_ + "." + key;
    if (const toml::node* n = table_.get(key))
        return file_ + line_of(n->source()) + ": " + full + " = " + value_text(*n) + ": ";
    return file_ + line_of(table_.source()) + ": " + full + ": ";
}

void TableReader::fail(const std::string& key, const std::string& problem) const {
    throw SceneError(where(key) + problem);
}

const toml::node* TableReader::get(const std::string& key) {
    known_.insert(key);
    return table_.get(key);
}

std::optional<double> TableReader::number(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    if (const auto* f = n->as_floating_point()) {
        if (!std::isfinite(f->get())) fail(key, "must be a finite number");
        return f->get();
    }
    if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
    fail(key, std::string("expected a number, found ") + type_name(*n));
}

std::optional<long long> TableReader::integer(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    if (const auto* i = n->as_integer()) return i->get();
    fail(key, std::string("expected an integer, found ") + type_name(*n));
}

std::optional<bool> TableReader::boolean(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    if (const auto* b = n->as_boolean()) return b->get();
    fail(key, std::string("expected true or false, found ") + type_name(*n));
}

std::optional<std::string> TableReader::string(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    if (const auto* s = n->as_string()) return s->get();
    fail(key, std::string("expected a string, found ") + type_name(*n));
}

std::optional<Vec3> TableReader::vec3(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    const auto* a = n->as_array();
    if (!a || a->size() != 3) fail(key, "expected an array of three numbers [x, y, z]");
    Vec3 v;
    for (std::size_t k = 0; k < 3; ++k) {
        const toml::node& e = *a->get(k);
        if (const auto* f = e.as_floating_point()) {
            v[static_cast<int>(k)] = f->get();
        } else if (const auto* i = e.as_integer()) {
            v[static_cast<int>(k)] = static_cast<double>(i->get());
        } else {
            fail(key, "expected an array of three numbers [x, y, z]");
        }
    }
    if (!v.allFinite()) fail(key, "every component must be finite");
    return v;
}

std::optional<std::vector<double>> TableReader::numbers(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return std::nullopt;
    const auto* a = n->as_array();
    if (!a || a->empty()) fail(key, "expected a non-empty array of numbers");
    std::vector<double> v;
    for (const toml::node& e : *a) {
        if (const auto* f = e.as_floating_point())
            v.push_back(f->get());
        else if (const auto* i = e.as_integer())
            v.push_back(static_cast<double>(i->get()));
        else
            fail(key, std::string("expected an array of numbers, found an element of type ") + type_name(e));
        if (!std::isfinite(v.back())) fail(key, "every element must be finite");
    }
    return v;
}

std::optional<Vec3> TableReader::vec3_or_scalar(const std::string& key) {
    const toml::node* n = table_.get(key);
    if (n && (n->is_floating_point() || n->is_integer())) {
        const double v = *number(key);
        return Vec3::Constant(v);
    }
    return vec3(key);
}

const toml::table* TableReader::table(const std::string& key) {
    const toml::node* n = get(key);
    if (!n) return nullptr;
    if (const auto* t = n->as_table()) return t;
    fail(key, std::string("expected a table [") + key + "], found " + type_name(*n));
}

std::vector<const toml::table*> TableReader::tables(const std::string& key) {
    std::vector<const toml::table*> out;
    const toml::node* n = get(key);
    if (!n) return out;
    if (const auto* t = n->as_table()) {  // a single [key] is accepted as one entry
        out.push_back(t);
        return out;
    }
    const auto* a = n->as_array();
    if (!a || !a->is_array_of_tables())
        fail(key, std::string("expected tables [[") + key + "]], found " + type_name(*n));
    for (const toml::node& e : *a) out.push_back(e.as_table());
    return out;
}

void TableReader::finish() const {
    std::vector<std::string> known(known_.begin(), known_.end());
    for (const auto& [k, node] : table_) {
        const std::string key(k.str());
        if (known_.count(key)) continue;
        const std::string full = prefix_.empty() ? key : prefix_ + "." + key;
        std::string msg = file_ + line_of(node.source()) + ": unknown key '" + full + "'";
        if (const std::string c = closest(key, known); !c.empty())
            msg += " (did you mean '" + (prefix_.empty() ? c : prefix_ + "." + c) + "'?)";
        else {
            msg += " (known here:";
            for (const std::string& kk : known) msg += " " + kk;
            msg += ")";
        }
        throw SceneError(msg);
    }
}

double TableReader::require_range(const std::string& key, double v, double lo, double hi,
                                  bool lo_open) const {
    if ((lo_open ? v > lo : v >= lo) && v <= hi) return v;
    std::ostringstream o;
    o << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
    fail(key, o.str());
}

long long TableReader::require_range(const std::string& key, long long v, long long lo,
                                     long long hi) const {
    if (v >= lo && v <= hi) return v;
    fail(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

}  // namespace oph
