#include "app/hardcases/scenarios.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <optional>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/blend.hpp"
#include "engine/state.hpp"
#include "engine/step.hpp"
#include "haptics/devices/device_request.hpp"
#include "haptics/devices/scripted_pose_device.hpp"
#include "haptics/devices/trajectory_device.hpp"
#include "haptics/session/metrics.hpp"

namespace oph::hardcases {

using haptics::Device;
using haptics::DeviceCapabilities;
using haptics::DeviceSample;
using haptics::TickRecord;

const char* to_string(Fault f) {
    switch (f) {
        case Fault::None: return "plain press";
        case Fault::Teleport10cmInside: return "10 cm teleport inside";
        case Fault::ZeroDistance: return "zero distance";
        case Fault::PlusInf: return "+Inf reading";
        case Fault::NaN: return "NaN reading";
        case Fault::Huge: return "1e30 reading";
        case Fault::Frozen: return "frozen reading";
        case Fault::Lost: return "device lost";
        case Fault::JumpThenLift: return "jump inside, then lift";
        case Fault::Slide180: return "180 degree turns";
    }
    return "?";
}

const char* to_string(ToolMove m) {
    switch (m) {
        case ToolMove::None: return "no tool";
        case ToolMove::LeverOverEdge: return "tool levered over an edge";
        case ToolMove::Turn180InPit: return "tool turned 180 deg in a pit";
        case ToolMove::NarrowGap: return "tool in a narrow gap";
    }
    return "?";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A path through knots (s, y offset from the top, x offset), 1 ms samples, linear between.
Trajectory piecewise(const Vec3& top, const std::vector<std::array<double, 3>>& knots) {
    Trajectory t;
    const double end = knots.back()[0];
    std::size_t k = 0;
    for (long i = 0; 1e-3 * static_cast<double>(i) <= end + 1e-12; ++i) {
        const double s = 1e-3 * static_cast<double>(i);
        while (k + 2 < knots.size() && s > knots[k + 1][0]) ++k;
        const auto& a = knots[k];
        const auto& b = knots[k + 1];
        const double u = std::clamp((s - a[0]) / (b[0] - a[0]), 0.0, 1.0);
        t.time_s.push_back(s);
        t.position_m.push_back(top + Vec3(a[2] + u * (b[2] - a[2]), a[1] + u * (b[1] - a[1]), 0.0));
    }
    return t;
}

Trajectory path_for(Fault f, const Vec3& top, double depth_m, double radius_m) {
    switch (f) {
        case Fault::ZeroDistance:
            // down to the contact's onset (the sphere touching: d = |u - l| = 0), held; then the
            // reading exactly on the surface, held; then lifted
            return piecewise(top, {{0.0, 0.01, 0.0}, {0.5, radius_m, 0.0}, {1.0, radius_m, 0.0},
                                   {1.2, 0.0, 0.0}, {1.7, 0.0, 0.0}, {2.0, 0.01, 0.0}, {2.5, 0.01, 0.0}});
        case Fault::JumpThenLift:
            // 2 mm in by 1 s; 5 cm below the top for 20 ms at 1.5 s; then 1 cm above, held
            return piecewise(top, {{0.0, 0.01, 0.0}, {1.0, -0.002, 0.0}, {1.4999, -0.002, 0.0}, {1.5, -0.05, 0.0},
                                   {1.5199, -0.05, 0.0}, {1.52, 0.01, 0.0}, {2.5, 0.01, 0.0}});
        case Fault::Slide180: {
            // 2 mm in by 1 s, then ±4 mm along x at 8 cm/s, reversing every 100 ms, for 1.6 s
            std::vector<std::array<double, 3>> k{{0.0, 0.01, 0.0}, {1.0, -0.002, 0.0}, {1.05, -0.002, 0.004}};
            double s = 1.05, x = 0.004;
            for (int i = 0; i < 16; ++i) {
                s += 0.1;
                x = -x;
                k.push_back({s, -0.002, x});
            }
            k.push_back({s + 0.05, -0.002, 0.0});
            k.push_back({s + 0.35, 0.01, 0.0});
            k.push_back({s + 0.85, 0.01, 0.0});
            return piecewise(top, k);
        }
        default: {
            Trajectory t = haptics::make_press_trajectory(top, depth_m);
            // hold 0.5 s clear of the object at the end: the release and the rest shape are measured there
            const double end = t.time_s.back();
            for (int i = 1; i <= 500; ++i) {
                t.time_s.push_back(end + 1e-3 * i);
                t.position_m.push_back(t.position_m.back());
            }
            return t;
        }
    }
}

/// Plays a path and misbehaves as `fault` says.
class FaultyDevice final : public Device {
public:
    FaultyDevice(Trajectory path, Fault fault, const Vec3& top)
        : inner_(std::move(path), haptics::virtual_capabilities("faulty device")), fault_(fault), top_(top) {}
    const DeviceCapabilities& capabilities() const override { return inner_.capabilities(); }
    DeviceSample read(double t) override {
        DeviceSample s = inner_.read(t);
        const auto in = [t](double from, double to) { return t >= from && t < to - 1e-9; };
        switch (fault_) {
            case Fault::Teleport10cmInside:
                if (in(1.5, 1.503)) s.position_m = top_ - Vec3(0.0, 0.1, 0.0);
                break;
            case Fault::PlusInf:
                if (in(1.5, 1.51)) s.position_m = Vec3(0.0, kInf, 0.0);
                break;
            case Fault::NaN:
                if (in(1.5, 1.51)) s.position_m = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
                break;
            case Fault::Huge:
                if (in(1.5, 1.51)) s.position_m = Vec3::Constant(1e30);
                break;
            case Fault::Frozen:
                if (in(1.2, 1.7)) {
                    if (!frozen_) frozen_ = s;
                    s = *frozen_;
                }
                break;
            case Fault::Lost:
                if (in(1.5, 1.6)) s.valid = false;
                break;
            default: break;
        }
        return s;
    }
    void set_force(const Vec3& f) override { inner_.set_force(f); }
    void set_wrench(const Vec3& f, const Vec3& tau) override { inner_.set_wrench(f, tau); }
    double duration_s() const { return inner_.trajectory().time_s.back(); }

private:
    haptics::TrajectoryDevice inner_;
    Fault fault_;
    Vec3 top_;
    std::optional<DeviceSample> frozen_;
};

double smooth(double t, double t0, double t1) {
    const double u = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
    return u * u * (3.0 - 2.0 * u);
}

/// A grip pose over time, relative to the object's top centre: a scripted 6-DOF device.
struct GripPath {
    std::function<Vec3(double)> position;  ///< offset from the top centre (m)
    std::function<Quat(double)> orientation;
    double duration_s = 0.0;
};

// The built-in capsule lies along x. Each path comes down from 1 cm above, does its move, and
// ends lifted 3 cm clear for 0.6 s (the release is measured there).
GripPath tool_path(ToolMove move) {
    const auto lift = [](double t, double t0, const Vec3& from) -> Vec3 { return from + smooth(t, t0, t0 + 0.4) * (Vec3(0, 0.03, 0) - from); };
    switch (move) {
        case ToolMove::LeverOverEdge: {
            // the grip 2 mm beyond the side x = +1 cm, the capsule reaching back over the top
            const Vec3 above(0.012, 0.013, 0.0), in(0.012, 0.001, 0.0);
            return {[=](double t) -> Vec3 { return t < 2.6 ? Vec3(above + smooth(t, 0.0, 0.8) * (in - above)) : lift(t, 2.6, in); },
                    [](double t) { return quat_exp(Vec3(0, 0, 0.6 * std::sin(2.0 * M_PI * smooth(t, 1.0, 2.4)))); }, 3.6};
        }
        case ToolMove::Turn180InPit: {
            const Vec3 above(0, 0.013, 0), in(0, 0.001, 0);
            return {[=](double t) -> Vec3 { return t < 3.2 ? Vec3(above + smooth(t, 0.0, 0.8) * (in - above)) : lift(t, 3.2, in); },
                    [](double t) {
                        return quat_exp(Vec3(0, 0, M_PI * smooth(t, 2.0, 3.0))) * quat_exp(Vec3(0, M_PI * smooth(t, 0.9, 1.9), 0));
                    },
                    4.2};
        }
        case ToolMove::NarrowGap: {
            // the capsule along z, down into the gap x in [-4, 4] mm to 1 cm below the top
            const Vec3 above(0, 0.013, 0), in(0, -0.01, 0);
            const auto pos = [=](double t) -> Vec3 {
                const Vec3 down = above + smooth(t, 0.0, 0.8) * (in - above);
                return down + Vec3(0.002 * std::sin(2.0 * M_PI * smooth(t, 0.9, 1.9)), 0, 0);
            };
            return {[=](double t) -> Vec3 { return t < 3.0 ? pos(t) : lift(t, 3.0, in); },
                    [](double t) { return quat_exp(Vec3(0, M_PI / 2 + 0.6 * std::sin(2.0 * M_PI * smooth(t, 1.9, 2.9)), 0)); }, 4.0};
        }
        case ToolMove::None: break;
    }
    return {};
}

/// A grip path's 6-DOF device (a torque limit of 0.5 N m), the path taken from `top`.
haptics::ScriptedPoseDevice grip_device(const GripPath& path, const Vec3& top) {
    DeviceCapabilities caps = haptics::virtual_capabilities("scripted grip");
    caps.max_torque_Nm = 0.5;
    return haptics::ScriptedPoseDevice([p = path.position, top](double t) -> Vec3 { return top + p(t); }, path.orientation, caps);
}

}  // namespace

std::function<Scene()> shipped(const std::string& name) {
    return [name] { return find_scene(name); };
}

Scene scene_of(const ObjectDesc& d) {
    Scene s;
    s.name = d.name;
    s.objects.push_back(d);
    return s;
}

HapticOutcome run_haptic(const HapticSpec& spec) {
    World world = make_world(spec.scene(), true);
    const Model& model = world.objects.front().model;
    const Vec3 top = haptics::top_of(model);
    const double r = spec.coupling.proxy_radius_m;
    haptics::SessionSettings ss;
    ss.coupling = spec.coupling;
    ss.haptic_rate_hz = spec.rate_hz;
    std::vector<TickRecord> ticks;
    if (spec.tool == ToolMove::None) {
        FaultyDevice device(path_for(spec.fault, top, spec.depth_m, r), spec.fault, top);
        haptics::HapticSession session(world, device, ss);
        session.run_lockstep(device.duration_s(), &ticks);
    } else {
        ss.tool = haptics::builtin_capsule();
        const Aabb box = bounds(model.rest_surface.positions);  // the paths start from the top's centre
        const GripPath path = tool_path(spec.tool);
        haptics::ScriptedPoseDevice device = grip_device(path, Vec3(box.center().x(), box.hi.y(), box.center().z()));
        haptics::HapticSession session(world, device, ss);
        session.run_lockstep(path.duration_s, &ticks);
    }

    HapticOutcome o;
    o.size_m = model.characteristic_length_m;
    o.min_penetration_m = kInf;
    for (std::size_t k = 0; k < ticks.size(); ++k) {
        const TickRecord& t = ticks[k];
        if (k > 0) o.zoh_bound_J += 0.5 * spec.coupling.k_f_N_per_m * (t.device_m - ticks[k - 1].device_m).squaredNorm();
        if (!(t.force_N.allFinite() && t.proxy_m.allFinite() && t.device_m.allFinite())) ++o.nonfinite;
        o.min_energy_J = std::min(o.min_energy_J, t.passivity_energy_J);
        o.min_penetration_m = std::min(o.min_penetration_m, t.penetration_m);
        o.rejected += t.reading_rejected ? 1 : 0;
        o.max_torque_Nm = std::max(o.max_torque_Nm, t.torque_Nm.norm());
        if (!t.torque_Nm.allFinite()) ++o.nonfinite;
    }
    const WorldObject& obj = world.objects.front();
    if (!all_finite(obj.state)) ++o.nonfinite;
    const haptics::RunMetrics m = haptics::measure_run(ticks, Vec3::UnitY(), r, 0.0, 0.0);
    o.max_force_N = m.max_force_N;
    o.delivered_J = m.passivity_J;
    o.pop_through = m.pop_through;
    o.final_force_N = m.final_force_N;
    // the release: from the first tick of the final stretch with the device clear of the rest
    // top (1 mm beyond the proxy's radius) until |F| < 0.05 N for good
    const auto clear = [&](const TickRecord& t) { return t.device_m.y() > top.y() + r + 1e-3; };
    std::size_t free_from = ticks.size();
    while (free_from > 0 && clear(ticks[free_from - 1])) --free_from;
    if (free_from == ticks.size()) {
        o.release_s = kInf;
    } else {
        std::size_t quiet = ticks.size();
        while (quiet > free_from && ticks[quiet - 1].force_N.norm() < 0.05) --quiet;
        o.release_s = quiet == ticks.size() ? kInf : ticks[quiet].time_s - ticks[free_from].time_s;
    }
    o.rest_deformation = max_deformation(obj.model, obj.state) / o.size_m;
    return o;
}

double rigid_rms(const std::vector<Vec3>& rest, const std::vector<Vec3>& cur, const std::vector<double>& w) {
    double W = 0.0;
    Vec3 cr = Vec3::Zero(), cc = Vec3::Zero();
    for (std::size_t i = 0; i < rest.size(); ++i) {
        W += w[i];
        cr += w[i] * rest[i];
        cc += w[i] * cur[i];
    }
    cr /= W;
    cc /= W;
    Mat3 H = Mat3::Zero();
    for (std::size_t i = 0; i < rest.size(); ++i) H += w[i] * (cur[i] - cc) * (rest[i] - cr).transpose();
    Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 D = Mat3::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
    const Mat3 R = svd.matrixU() * D * svd.matrixV().transpose();
    double e = 0.0;
    for (std::size_t i = 0; i < rest.size(); ++i) e += w[i] * (cur[i] - cc - R * (rest[i] - cr)).squaredNorm();
    return std::sqrt(e / W);
}

EngineOutcome run_engine(const ObjectDesc& d, double seconds, const std::function<void(const Model&, State&)>& start) {
    const Model model = build_model(d);
    State state = make_rest_state(model);
    Workspace ws;
    ws.resize_for(model);
    Surface surface = make_surface(model);
    if (start) start(model, state);
    const Aabb rest = bounds(model.rest_position_m);
    const double L = model.characteristic_length_m;
    const double e0 = rigid_rms(model.rest_position_m, state.position_m, model.mass_kg);
    const long steps = std::lround(std::ceil(seconds / d.solver.dt_s - 1e-9));
    EngineOutcome o;
    o.min_plane_gap = model.effects.planes.empty() ? 0.0 : kInf;
    for (long s = 0; s < steps; ++s) {
        step(model, state, ws);
        if (!all_finite(state)) {
            o.finite = false;
            return o;
        }
        for (const Vec3& x : state.position_m) {
            const Vec3 out = (x - rest.hi).cwiseMax(rest.lo - x).cwiseMax(0.0);
            o.max_excursion = std::max(o.max_excursion, out.norm() / L);
            for (const PlaneCollider& p : model.effects.planes)
                o.min_plane_gap = std::min(o.min_plane_gap, (p.normal.dot(x) - p.offset_m) / L);
        }
    }
    blend(model, state, surface);
    for (const Vec3& v : surface.positions_m) o.finite = o.finite && v.allFinite();
    for (const Vec3& n : surface.normals) o.normals_unit = o.normals_unit && std::abs(n.norm() - 1.0) < 1e-9;
    o.final_deformation = max_deformation(model, state) / L;
    const double e1 = rigid_rms(model.rest_position_m, state.position_m, model.mass_kg);
    o.final_shape_error = e1 / L;
    o.shape_error_ratio = e0 > 0.0 ? e1 / e0 : 0.0;
    o.max_displacement = max_displacement(model, state) / L;
    o.surface_rigid_rms_m = rigid_rms(model.rest_surface.positions, surface.positions_m,
                                      std::vector<double>(model.rest_surface.positions.size(), 1.0));
    return o;
}

}  // namespace oph::hardcases
