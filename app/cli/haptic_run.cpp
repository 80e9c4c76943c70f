#include "app/cli/haptic_run.hpp"

#include "app/cli/args.hpp"
#include "haptics/session.hpp"
#include "haptics/simulated_hand.hpp"

namespace oph::cli {

Trajectory resolve_trajectory(const std::string& name, const Model& model, const PressPlan& plan) {
    if (name == "press") return haptics::make_press_trajectory(haptics::top_of(model), plan.depth_m, plan.timing);
    return load_trajectory_csv(name);
}

namespace {

haptics::DeviceCapabilities virtual_capabilities(const std::string& name) {
    haptics::DeviceCapabilities c;
    c.name = name;
    c.workspace_m.lo = Vec3::Constant(-1.0);
    c.workspace_m.hi = Vec3::Constant(1.0);
    c.max_force_N = 20.0;
    c.max_stiffness_N_per_m = 1e5;
    return c;
}

}  // namespace

std::unique_ptr<haptics::Device> make_device(const std::string& kind, const Trajectory& path) {
    if (kind == "trajectory")
        return std::make_unique<haptics::TrajectoryDevice>(path, virtual_capabilities("scripted trajectory"));
    if (kind == "hand")
        return std::make_unique<haptics::SimulatedHand>(path, haptics::HandParams{}, virtual_capabilities("simulated hand"));
    throw UsageError("--device = '" + kind + "': expected 'trajectory' or 'hand'");
}

CouplingDesc::Kind parse_coupling(const std::string& name) {
    if (name == "force") return CouplingDesc::Kind::ForceBased;
    if (name == "constraint") return CouplingDesc::Kind::HapticConstraint;
    if (name == "xpbd") return CouplingDesc::Kind::Xpbd;
    throw UsageError("--coupling = '" + name + "': expected force, constraint or xpbd");
}

}  // namespace oph::cli
