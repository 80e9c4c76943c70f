#include "haptics/tool/tool.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>
#include <sstream>

#include "engine/scene_reader.hpp"
#include "engine/scenes.hpp"

namespace oph::haptics {

double ToolDesc::extent_m() const {
    double e = 0.0;
    for (const ToolPart& p : parts) e = std::max(e, std::max(p.a_m.norm(), p.b_m.norm()) + p.radius_m);
    return e;
}

double ToolDesc::reach_below_grip_m(double sphere_radius_m) const {
    if (parts.empty()) return sphere_radius_m;
    double reach = -1e300;
    for (const ToolPart& p : parts) reach = std::max(reach, p.radius_m - std::min(p.a_m.y(), p.b_m.y()));
    return reach;
}

double ToolDesc::pop_through_radius_m(double sphere_radius_m) const {
    return parts.empty() ? sphere_radius_m : std::numeric_limits<double>::infinity();
}

ToolDesc builtin_capsule() {
    ToolDesc t;
    t.name = "capsule";
    t.parts.push_back({Vec3(-0.015, 0.0, 0.0), Vec3(0.015, 0.0, 0.0), 0.003});
    return t;
}

const std::vector<std::string>& builtin_tool_names() {
    static const std::vector<std::string> names{"sphere", "capsule"};
    return names;
}

std::string tool_problem(const ToolDesc& t) {
    std::ostringstream o;
    if (t.parts.size() > static_cast<std::size_t>(kMaxToolParts)) {
        o << "parts: " << t.parts.size() << " parts: at most " << kMaxToolParts;
        return o.str();
    }
    for (std::size_t k = 0; k < t.parts.size(); ++k) {
        const ToolPart& p = t.parts[k];
        if (!(p.radius_m > 0.0 && p.radius_m <= kMaxToolRadius_m)) {
            o << "parts[" << k << "].radius_m = " << p.radius_m << ": expected (0, " << kMaxToolRadius_m << "] m";
            return o.str();
        }
        for (const auto& [field, v] : {std::pair{"a_m", &p.a_m}, std::pair{"b_m", &p.b_m}})
            if (!v->allFinite() || v->norm() > kMaxToolExtent_m) {
                o << "parts[" << k << "]." << field << " = [" << v->x() << ", " << v->y() << ", " << v->z()
                  << "]: expected finite and within " << kMaxToolExtent_m << " m of the grip";
                return o.str();
            }
    }
    return "";
}

namespace {

// The [[capsule]] and [[sphere]] tables of a tool file or a scene's [tool] table.
void read_parts(TableReader& r, ToolDesc& t) {
    const std::string where = r.prefix().empty() ? "" : r.prefix() + ".";
    int k = 0;
    for (const toml::table* c : r.tables("capsule")) {
        TableReader p(*c, where + "capsule[" + std::to_string(k++) + "]", r.file());
        const auto a = p.vec3("a_m"), b = p.vec3("b_m");
        const auto rad = p.number("radius_m");
        if (!a) p.fail("a_m", "missing: a capsule needs a_m, b_m and radius_m");
        if (!b) p.fail("b_m", "missing: a capsule needs a_m, b_m and radius_m");
        if (!rad) p.fail("radius_m", "missing: a capsule needs a_m, b_m and radius_m");
        const ToolPart part{*a, *b, *rad};
        p.require_range("radius_m", part.radius_m, 0.0, kMaxToolRadius_m, true);
        if (a->norm() > kMaxToolExtent_m) p.fail("a_m", "farther than " + std::to_string(kMaxToolExtent_m) + " m from the grip");
        if (b->norm() > kMaxToolExtent_m) p.fail("b_m", "farther than " + std::to_string(kMaxToolExtent_m) + " m from the grip");
        p.finish();
        t.parts.push_back(part);
    }
    k = 0;
    for (const toml::table* s : r.tables("sphere")) {
        TableReader p(*s, where + "sphere[" + std::to_string(k++) + "]", r.file());
        const auto c = p.vec3("centre_m");
        const auto rad = p.number("radius_m");
        if (!c) p.fail("centre_m", "missing: a sphere needs centre_m and radius_m");
        if (!rad) p.fail("radius_m", "missing: a sphere needs centre_m and radius_m");
        p.require_range("radius_m", *rad, 0.0, kMaxToolRadius_m, true);
        if (c->norm() > kMaxToolExtent_m) p.fail("centre_m", "farther than " + std::to_string(kMaxToolExtent_m) + " m from the grip");
        p.finish();
        t.parts.push_back({*c, *c, *rad});
    }
    if (t.parts.size() > static_cast<std::size_t>(kMaxToolParts))
        r.fail(t.parts.size() > 0 ? "sphere" : "capsule",
               std::to_string(t.parts.size()) + " parts: a tool has at most " + std::to_string(kMaxToolParts));
}

ToolDesc read_tool_file_table(const toml::table& root, const std::string& path) {
    TableReader r(root, "", path);
    ToolDesc t;
    t.name = r.string("name").value_or(path);
    read_parts(r, t);
    if (t.parts.empty()) throw SceneError(path + ": a tool file needs at least one [[capsule]] or [[sphere]]");
    r.finish();
    return t;
}

}  // namespace

ToolDesc parse_tool_text(std::string_view text, const std::string& path) {
    return read_tool_file_table(parse_toml_text(text, path), path);
}

ToolDesc load_tool_file(const std::string& path) { return read_tool_file_table(parse_toml_file(path, "tool"), path); }

ToolDesc resolve_tool(const std::string& name) {
    if (name == "sphere") return ToolDesc{};
    if (name == "capsule") return builtin_capsule();
    if (!std::filesystem::exists(name)) {
        std::string msg = "tool '" + name + "': not a built-in (sphere, capsule) and no such file";
        if (const std::string c = closest(name, builtin_tool_names()); !c.empty()) msg += " (did you mean '" + c + "'?)";
        throw SceneError(msg);
    }
    return load_tool_file(name);
}

ToolDesc read_tool_table(TableReader& r, const std::string& base_dir) {
    ToolDesc t;
    const auto builtin = r.string("builtin");
    const auto file = r.string("file");
    read_parts(r, t);
    const int ways = (builtin ? 1 : 0) + (file ? 1 : 0) + (t.parts.empty() ? 0 : 1);
    if (ways != 1)
        r.fail(builtin ? "builtin" : (file ? "file" : "capsule"),
               "a [tool] table names exactly one of builtin, file or inline [[tool.capsule]]/[[tool.sphere]] parts");
    if (builtin) {
        if (*builtin == "sphere") t = ToolDesc{};
        else if (*builtin == "capsule") t = builtin_capsule();
        else r.fail("builtin", "expected 'sphere' or 'capsule'");
    } else if (file) {
        std::filesystem::path p(*file);
        if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
        if (!std::filesystem::exists(p)) r.fail("file", "no such tool file: " + p.string());
        t = load_tool_file(p.string());
    } else {
        t.name = r.file() + " [tool]";
    }
    r.finish();
    return t;
}

}  // namespace oph::haptics
