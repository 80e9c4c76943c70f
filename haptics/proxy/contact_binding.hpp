// Where a point of the surface lives in the particles' frames: the contact point of the
// proxy, bound to the particles that skin its triangle. The same weights that blend the
// surface (method.md section 2) say how much each particle carries the contact, so the
// haptic constraint pushes exactly the particles that move the touched surface.
#pragma once

#include <array>

#include "engine/model.hpp"
#include "engine/state.hpp"

namespace oph::haptics {

/// At most 3 vertices x 16 influences, merged by particle.
inline constexpr int kMaxBoundParticles = 48;

struct ContactBinding {
    int count = 0;
    std::array<int, kMaxBoundParticles> particle{};
    std::array<double, kMaxBoundParticles> weight{};          ///< w_p >= 0, Σ w_p = 1
    std::array<Vec3, kMaxBoundParticles> offset_body_m{};     ///< R̄_pᵀ (c̄ - x̄_p)
};

/// Binds the point with barycentric coordinates `bary` on `triangle` of the rest surface:
/// w_p = Σ_v bary_v · skin_weight(v, p). No allocation.
ContactBinding bind_contact(const Model& model, int triangle, const Vec3& bary);

/// The bound point carried by the particles: Σ_p w_p (x_p + R_p ō_p), from the current
/// positions and orientations.
Vec3 bound_point(const ContactBinding& b, const State& state);

/// The same from the predicted positions and orientations (inside a step).
Vec3 bound_point(const ContactBinding& b, const Predicted& predicted);

}  // namespace oph::haptics
