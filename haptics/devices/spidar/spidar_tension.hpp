// Wrench -> eight string tensions (method.md section 7): the bounded least-squares problem
//
//   minimise  lambda_t |D t - f|^2 + lambda_r |M t - tau|^2 + s |t|^2 + c |t - t_prev|^2
//   subject to t_min <= t_i <= t_max
//
// D, M: the force and torque rows of the structure matrix W (spidar_pose.hpp). Written as the
// box-constrained quadratic  minimise 1/2 t^T H t - b^T t  with
//   H = 2 (lambda_t D^T D + lambda_r M^T M + (s + c) I),  b = 2 (lambda_t D^T f + lambda_r M^T tau + c t_prev),
// strictly convex for s + c > 0, and solved exactly by a primal active-set method: each
// iteration solves the equality subproblem on the free tensions (the others held at their
// bounds), steps towards it as far as the box allows (fixing the blocking tension), and once
// the subproblem's solution is inside the box, frees the bound tension whose multiplier has
// the wrong sign. It stops at a point satisfying the KKT conditions (kkt_violation() below)
// or after max_iterations (converged = false, the last feasible iterate is kept).
#pragma once

#include <string>

#include "haptics/devices/spidar/spidar_pose.hpp"

namespace oph::haptics {

using Tensions = Eigen::Matrix<double, kSpidarMotors, 1>;

struct TensionSettings {
    double lambda_force = 1.0;          ///< lambda_t (1/N^2 scale: weights |force error|^2)
    /// lambda_r; 0 = 1 / L^2 with L the grip radius, so 1 N at the grip's rim weighs as 1 N
    double lambda_torque = 0.0;
    double regularisation = 1e-9;       ///< s (relative to lambda_t): picks the smallest tensions
                                        ///< among those that realise the wrench
    double continuity = 0.0;            ///< c: weight of |t - t_prev|^2 (0 = off)
    int max_iterations = 40;            ///< active-set iterations, >= 1
    double feasible_force_N = 1e-6;     ///< a wrench is realised when its force error is below
    double feasible_torque_Nm = 1e-6;   ///< this and its torque error below this
};
/// Empty when usable, else the field, value and range.
std::string validate(const TensionSettings& s);

struct TensionResult {
    Tensions tension_N = Tensions::Zero();
    Vec3 force_N = Vec3::Zero();        ///< realised: D t
    Vec3 torque_Nm = Vec3::Zero();      ///< realised: M t
    double force_error_N = 0.0;         ///< |D t - f|
    double torque_error_Nm = 0.0;       ///< |M t - tau|
    bool feasible = true;               ///< both errors within the settings' tolerances
    bool converged = true;              ///< KKT reached within max_iterations
    int iterations = 0;
};

/// The box QP of the header. `previous` is t_prev (used when continuity > 0) and the warm
/// start. Allocation-free.
TensionResult solve_tensions(const StructureMatrix& w, const Vec3& force_N, const Vec3& torque_Nm,
                             double t_min_N, double t_max_N, const Tensions& previous,
                             const TensionSettings& settings, double grip_radius_m);

/// The largest violation of the KKT conditions of min 1/2 t^T H t - b^T t on [lo, hi]:
/// g = H t - b must be 0 on free tensions, >= 0 at the lower bound, <= 0 at the upper, and t
/// must lie in the box. Returned in units of g (a tension within `at_bound` of a bound counts
/// as on it).
double kkt_violation(const Eigen::Matrix<double, kSpidarMotors, kSpidarMotors>& h, const Tensions& b,
                     const Tensions& t, double lo, double hi, double at_bound = 1e-12);

/// H and b of the header's quadratic (for kkt_violation and tests).
void tension_quadratic(const StructureMatrix& w, const Vec3& force_N, const Vec3& torque_Nm, const Tensions& previous,
                       const TensionSettings& settings, double grip_radius_m,
                       Eigen::Matrix<double, kSpidarMotors, kSpidarMotors>& h, Tensions& b);

}  // namespace oph::haptics
