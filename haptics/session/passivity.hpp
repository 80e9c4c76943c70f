// The time-domain passivity observer and controller at the user's port (Hannaford & Ryu
// 2002): the observer sums the energy the user has put into the virtual environment,
//   E(n) = E(n-1) - F(n-1) . (x(n) - x(n-1))          (J; F on the user, x the device),
// which a passive environment keeps >= 0. When E(n) < 0 the environment (here: an explicit
// coupling that diverges) has created energy, and the controller adds a damper against the
// device's velocity v(n) = (x(n) - x(n-1)) / h that dissipates the deficit in one tick:
//   alpha = -E(n) / (h |v|^2),  F_pc = -alpha v,   alpha <= max_damping.
// The observer counts what the applied force (the controller's part included) actually did
// over the measured motion, so the dissipation is credited when it happens, not assumed.
// Out of contact the environment stores no energy, so the observer starts again from 0: a
// deficit left by one contact (or by a reading that jumped) must not turn into a drag on a
// hand moving in free space.
// Runs in the 1 kHz tick: a few flops, no allocation. The paper experiment switches it off,
// so its force-based baseline stays the paper's.
#pragma once

#include <algorithm>

#include "engine/math.hpp"

namespace oph::haptics {

struct PassivitySettings {
    bool enabled = true;
    double max_damping_Ns_per_m = 50.0;  ///< the controller's damper at most (N s/m); > 0
};

class PassivityController {
public:
    explicit PassivityController(const PassivitySettings& s = {}) : settings_(s) {}

    /// One tick: `applied_N` is the force rendered at the previous tick, `moved_m` the device's
    /// displacement since, `h_s` the time since, `in_contact` whether the proxy touches; for a
    /// 6-DOF tool also the torque rendered at the previous tick and the grip's turn since (its
    /// rotation vector, rad), whose work the observer counts too. Returns the controller's force
    /// (N), zero while the environment is passive or when switched off (the observer still
    /// observes); its damper acts on the translation only.
    Vec3 update(const Vec3& applied_N, const Vec3& moved_m, double h_s, bool in_contact,
                const Vec3& applied_Nm = Vec3::Zero(), const Vec3& turned_rad = Vec3::Zero()) {
        damping_Ns_per_m_ = 0.0;
        if (!in_contact) {
            energy_J_ = 0.0;
            return Vec3::Zero();
        }
        energy_J_ -= applied_N.dot(moved_m) + applied_Nm.dot(turned_rad);
        const double v2 = moved_m.squaredNorm() / (h_s * h_s);
        if (!settings_.enabled || !(energy_J_ < 0.0) || !(v2 > 1e-18) || !(h_s > 0.0)) return Vec3::Zero();
        damping_Ns_per_m_ = std::min(-energy_J_ / (h_s * v2), settings_.max_damping_Ns_per_m);
        ++active_ticks_;
        return -damping_Ns_per_m_ * moved_m / h_s;
    }
    double energy_J() const { return energy_J_; }              ///< E(n): < 0 means energy was created
    double damping_Ns_per_m() const { return damping_Ns_per_m_; }  ///< this tick's alpha
    long active_ticks() const { return active_ticks_; }
    void set(const PassivitySettings& s) { settings_ = s; }

private:
    PassivitySettings settings_;
    double energy_J_ = 0.0;
    double damping_Ns_per_m_ = 0.0;
    long active_ticks_ = 0;
};

}  // namespace oph::haptics
