// A rigid tool held at the device's pose (issue 17; docs/tools.md): a few capsules and spheres
// in the grip's frame. The built-in "sphere" is today's 3-DOF proxy (radius
// CouplingDesc::proxy_radius_m, at the grip centre) and keeps that path; every other tool is
// simulated by the 6-DOF proxy (haptics/tool/tool_proxy.hpp). Units: metres.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/math.hpp"

namespace oph {
class TableReader;
}

namespace oph::haptics {

/// One part of a tool: the capsule of radius radius_m around the segment a_m-b_m (in the
/// grip's frame: the device's position is its origin, its orientation its axes); a sphere
/// when a_m == b_m.
struct ToolPart {
    Vec3 a_m = Vec3::Zero();
    Vec3 b_m = Vec3::Zero();
    double radius_m = 0.001;
    bool sphere() const { return a_m == b_m; }
};

/// The most parts a tool may have (a tool mesh's sphere set included): bounds a tick's cost.
inline constexpr int kMaxToolParts = 32;
/// Bounds a tool file checks: a part's radius in (0, kMaxToolRadius_m], every point within
/// kMaxToolExtent_m of the grip (a SPIDAR-G6's grip is about 4 cm across).
inline constexpr double kMaxToolRadius_m = 0.05;
inline constexpr double kMaxToolExtent_m = 0.2;

struct ToolDesc {
    std::string name = "sphere";  ///< "sphere", "capsule" or the file it came from
    /// Empty: the built-in sphere, i.e. the 3-DOF proxy. Otherwise 1..kMaxToolParts parts.
    std::vector<ToolPart> parts;
    /// A tool of one sphere centred on the grip (its radius; else 0): turning it changes nothing,
    /// so it is the 3-DOF proxy of that radius.
    double grip_sphere_radius_m() const {
        return parts.size() == 1 && parts[0].sphere() && parts[0].a_m == Vec3::Zero() ? parts[0].radius_m : 0.0;
    }
    /// Held by the 3-DOF proxy: the built-in sphere, or one sphere on the grip.
    bool three_dof() const { return parts.empty() || grip_sphere_radius_m() > 0.0; }
    /// The farthest any point of the tool lies from the grip (m): max |a|, |b| plus radius.
    double extent_m() const;
    /// How far the tool reaches below the grip at the calibration pose (m, along -y): its
    /// lowest part's lowest point. The built-in sphere's is sphere_radius_m (the coupling's
    /// proxy radius). A press's rest height of the grip is the top plus this.
    double reach_below_grip_m(double sphere_radius_m) const;
    /// The radius RunMetrics::pop_through tests the record's penetration against (m): the
    /// built-in sphere's, sphere_radius_m (its centre below the surface). A 6-DOF tool's
    /// penetration comes from unsigned distances to its parts' axes, so it cannot show an axis
    /// below the surface: infinity, pop-through is not counted for a tool (its "outside"
    /// invariants and the stranded release watch it instead).
    double pop_through_radius_m(double sphere_radius_m) const;
};

/// The built-in stylus: a capsule 30 mm long along the grip's x axis, centred on the grip,
/// radius 3 mm.
ToolDesc builtin_capsule();
/// "sphere", "capsule".
const std::vector<std::string>& builtin_tool_names();

/// "" when usable, else "parts[K].FIELD = VALUE: expected ..." (the first problem).
std::string tool_problem(const ToolDesc& tool);

/// A built-in by name, or a tool file (TOML, below) by path. Throws SceneError naming the
/// file, line, key and value (or "tool 'X': not a built-in (sphere, capsule) and no such file").
ToolDesc resolve_tool(const std::string& name_or_path);

/// A tool file's text: optional name = "...", then [[capsule]] tables (a_m, b_m, radius_m) and
/// [[sphere]] tables (centre_m, radius_m), in the grip's frame (m). `path` names it in messages.
ToolDesc parse_tool_text(std::string_view text, const std::string& path);
ToolDesc load_tool_file(const std::string& path);

/// A scene's [tool] table: builtin = "sphere"|"capsule", or file = "PATH" (relative to the
/// scene's directory `base_dir`), or inline [[tool.capsule]] / [[tool.sphere]] tables.
ToolDesc read_tool_table(TableReader& table, const std::string& base_dir);

}  // namespace oph::haptics
