// SPIDAR-G6 kinematics (method.md section 7): string lengths from the grip pose, the
// structure matrix shared by the pose solve and the tension solve, calibration, and the pose
// from measured lengths by damped Gauss-Newton.
//
//   l_i(p, R) = |m_i - (p + R a_i)|                        string length (m)
//   u_i = (m_i - p - R a_i) / l_i                          unit direction, grip point -> motor
//   W = [u_1 ... u_8 ; (R a_1) x u_1 ... (R a_8) x u_8]    6 x 8; row i of the pose Jacobian
//                                                          J = W^T is [u_i^T, (R a_i x u_i)^T]
// A tension t_i >= 0 pulls the grip by t_i u_i, so W t is the wrench (force; torque about the
// grip centre) the strings apply; and a small motion (dp, dtheta) changes l by -W^T (dp, dtheta).
// Gauss-Newton on l_meas: delta = (J^T J + sigma I)^-1 J^T (l_calc - l_meas), p += delta_p,
// R = exp(delta_theta) R. The rotation is solved in units of the grip radius (theta L), so the
// six unknowns have the same scale and sigma is relative.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

#include <Eigen/Core>

#include "haptics/devices/spidar/spidar_frame.hpp"

namespace oph::haptics {

using SpidarLengths = std::array<double, kSpidarMotors>;
using SpidarCounts = std::array<std::int32_t, kSpidarMotors>;
using StructureMatrix = Eigen::Matrix<double, 6, kSpidarMotors>;

/// The grip's pose in frame coordinates.
struct SpidarPose {
    Vec3 position_m = Vec3::Zero();
    Quat orientation = Quat::Identity();
};

/// String lengths l_i at `pose` (m).
SpidarLengths string_lengths(const SpidarFrame& frame, const SpidarPose& pose);

/// W at `pose`: column i = [u_i; (R a_i) x u_i]. Allocation-free.
void structure_matrix(const SpidarFrame& frame, const SpidarPose& pose, StructureMatrix& w);

/// The largest |a_i| (m): the length scale of the rotation unknowns.
double grip_radius_m(const SpidarFrame& frame);

/// Encoder offsets and reference lengths, set with the grip at the centre (identity pose):
/// length_i = reference_i + (count_i - offset_i) x metres_per_count_i.
struct SpidarCalibration {
    SpidarCounts offset{};
    SpidarLengths reference_m{};
};
/// Calibration from the counts read with the grip at the frame centre, pose identity.
SpidarCalibration calibrate(const SpidarFrame& frame, std::span<const std::int32_t> counts);
/// Lengths (m) from raw counts. Allocation-free.
void lengths_from_counts(const SpidarFrame& frame, const SpidarCalibration& cal,
                         std::span<const std::int32_t> counts, SpidarLengths& out);

struct PoseSolverSettings {
    int max_iterations = 8;            ///< Gauss-Newton iterations per solve (per tick), >= 1
    double damping = 1e-3;             ///< sigma, relative to the unit-scaled J^T J
    double step_tolerance_m = 1e-8;    ///< converged when |delta| (m, rotation x L) falls below
};
/// Empty when usable, else the field, value and range.
std::string validate(const PoseSolverSettings& s);

/// What one solve did.
struct PoseSolveResult {
    int iterations = 0;
    bool converged = false;      ///< the last step was below step_tolerance_m
    bool finite = true;          ///< false: a step went non-finite; the pose was kept
    double residual_rms_m = 0.0; ///< rms of l_calc - l_meas at the returned pose (m)
    double last_step_m = 0.0;    ///< |delta| of the last iteration (m)
};

/// Refines `pose` (warm start: the last tick's pose) towards `measured` lengths. Never
/// returns a non-finite pose: a non-finite step stops the solve and keeps the last finite
/// pose (finite = false, converged = false). Allocation-free.
PoseSolveResult solve_pose(const SpidarFrame& frame, const SpidarLengths& measured, SpidarPose& pose,
                           const PoseSolverSettings& settings = {});

}  // namespace oph::haptics
