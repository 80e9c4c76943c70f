#include "app/cli/haptic_run.hpp"

#include "app/cli/usage_error.hpp"
#include "haptics/session/session.hpp"
#include <algorithm>

#include "haptics/devices/registry/device_registry.hpp"

namespace oph::cli {

Trajectory resolve_trajectory(const std::string& name, const Model& model, const PressPlan& plan) {
    if (name == "press") return haptics::make_press_trajectory(haptics::top_of(model), plan.depth_m, plan.timing);
    return load_trajectory_csv(name);
}

std::unique_ptr<haptics::Device> make_device(const std::string& kind, const Trajectory& path,
                                             const haptics::DeviceDesc& scene_device) {
    const std::vector<std::string> kinds = haptics::device_kinds();
    if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
        std::string msg = "--device = '" + kind + "': expected";
        for (const std::string& k : kinds) msg += " '" + k + "'";
        throw UsageError(msg);
    }
    haptics::DeviceRequest q = haptics::device_request(scene_device, path);
    q.kind = kind;
    return haptics::make_device(q);
}

CouplingDesc::Kind parse_coupling(const std::string& name) {
    const haptics::CouplingKindInfo* row = haptics::find_coupling(name);
    if (!row || row->kind == CouplingDesc::Kind::None)  // a haptic run couples: 'none' is no choice here
        throw UsageError("--coupling = '" + name + "': expected " + coupling_choices(", "));
    return row->kind;
}

std::string coupling_choices(const std::string& sep) {
    std::vector<std::string> keys;
    for (const haptics::CouplingKindInfo& row : haptics::coupling_table())
        if (row.kind != CouplingDesc::Kind::None) keys.emplace_back(row.key);
    std::string s;
    for (std::size_t i = 0; i < keys.size(); ++i)
        s += (i == 0 ? "" : (sep == ", " && i + 1 == keys.size()) ? " or " : sep) + keys[i];
    return s;
}

}  // namespace oph::cli
