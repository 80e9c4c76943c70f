#include "haptics/scene/haptic_scene.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <utility>

#include "engine/scene_reader.hpp"

namespace oph::haptics {

namespace {

RecordDesc read_record_table(TableReader& r) {
    RecordDesc rec;
    rec.csv_path = r.string("csv").value_or("");
    if (const auto v = r.number("rate_hz")) rec.rate_hz = r.require_range("rate_hz", *v, 1.0, 20000.0);
    rec.surface = r.boolean("surface").value_or(false);
    r.finish();
    return rec;
}

/// SceneError for a table neither layer reads: "FILE:LINE: unknown key 'K' (did you mean ...)".
[[noreturn]] void refuse_table(const std::string& path, const std::string& key, const toml::table& t) {
    std::vector<std::string> known = engine_scene_tables();
    for (const std::string& k : haptic_scene_tables()) known.push_back(k);
    std::ostringstream msg;  // (a stream: GCC 12's -Wrestrict misfires on chained string +=)
    msg << path;
    if (const auto& src = t.source(); src.begin.line > 0) msg << ":" << src.begin.line;
    msg << ": unknown key '" << key << "'";
    if (const std::string c = closest(key, known); !c.empty()) msg << " (did you mean '" << c << "'?)";
    throw SceneError(msg.str());
}

/// The haptic layer's tables of an engine scene read from `path`.
HapticScene read_haptic_tables(Scene engine_part, const std::string& path) {
    HapticScene s;
    static_cast<Scene&>(s) = std::move(engine_part);
    const std::string dir = std::filesystem::path(path).parent_path().string();
    for (const auto& [key, table] : s.foreign_tables) {
        TableReader r(*table, key, path);
        if (key == "coupling")
            s.coupling = read_coupling_table(r);
        else if (key == "device")
            s.device = read_device_table(r, dir);
        else if (key == "record")
            s.record = read_record_table(r);
        else if (key == "tool")
            s.tool = read_tool_table(r, dir);
        else
            refuse_table(path, key, *table);
    }
    if (s.coupling.kind != CouplingDesc::Kind::None && s.device.none())
        throw SceneError(path + ": coupling.kind = '" + to_string(s.coupling.kind) +
                         "' conflicts with device.kind = 'none' (a coupling needs a device to follow)");
    return s;
}

}  // namespace

const std::vector<std::string>& haptic_scene_tables() {
    static const std::vector<std::string> keys{"coupling", "device", "record", "tool"};
    return keys;
}

HapticScene load_haptic_scene(const std::string& path) { return read_haptic_tables(load_scene_file(path), path); }

HapticScene load_haptic_scene_text(std::string_view text, const std::string& path) {
    return read_haptic_tables(load_scene_text(text, path), path);
}

World make_haptic_world(const HapticScene& s, bool surface_wanted) {
    return make_world(s, surface_wanted || s.record.surface || !s.device.none());
}

HapticScene find_haptic_scene(const std::string& name_or_path) {
    return load_haptic_scene(find_asset_toml(name_or_path, "scenes", "scene"));
}

}  // namespace oph::haptics
