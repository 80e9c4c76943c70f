// Accuracy measures of the study (issue 7, method.md section 8): the shape-matching
// residual of a state, its mechanical energy, and the distance between two surfaces.
// Each is a plain function of model and state, so the study, the live probe and the tests
// measure exactly the same quantity.
#pragma once

#include <vector>

#include "engine/model.hpp"
#include "engine/state.hpp"

namespace oph::study {

/// The constraint residual (m): the mean over particles of |x_i - ḡ_i|, where ḡ_i is the
/// mean over the groups holding i of the shape-matching goal g_i = R_G (x̄_i - c̄) + c,
/// formed from the state's positions x and orientations (not from predictions):
///   c = Σ w_i x_i / M,  A = Σ (R_i moment_rest_i + w_i (x_i - c)(x̄_i - c̄)ᵀ),
///   R_G = rotation of A (warm-started from the state's group rotation, cold-start safe),
/// exactly the goals one projection of the step would pull toward (method.md section 1).
/// It is zero (to round-off) for any rigid motion of the rest shape and grows with
/// deformation; a converged stiff solver drives it to zero, a soft one (k < 1) under load
/// leaves the part the load sustains. Anchored particles are included like the others.
/// Allocates (a goal sum per particle): call outside the 1 kHz loop and the physics step.
double shape_matching_residual(const Model& model, const State& state);

/// Σ ½ m v² + ½ ωᵀ I ω - Σ m a·x over the model's uniform accelerations (J): kinetic plus
/// the potential of gravity (zero potential at the origin).
double mechanical_energy(const Model& model, const State& state);

/// RMS and max distance between two equally long point lists (m).
struct PointError {
    double rms_m = 0.0;
    double max_m = 0.0;
};
PointError point_error(const std::vector<Vec3>& a, const std::vector<Vec3>& b);

}  // namespace oph::study
