#include "haptics/devices/spidar/spidar_pose.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>

namespace oph::haptics {

SpidarLengths string_lengths(const SpidarFrame& f, const SpidarPose& pose) {
    SpidarLengths l{};
    const Mat3 r = pose.orientation.toRotationMatrix();
    for (std::size_t i = 0; i < l.size(); ++i)
        l[i] = (f.motors[i].position_m - pose.position_m - r * f.motors[i].grip_point_m).norm();
    return l;
}

void structure_matrix(const SpidarFrame& f, const SpidarPose& pose, StructureMatrix& w) {
    const Mat3 r = pose.orientation.toRotationMatrix();
    for (int i = 0; i < kSpidarMotors; ++i) {
        const SpidarMotor& m = f.motors[static_cast<std::size_t>(i)];
        const Vec3 ra = r * m.grip_point_m;
        const Vec3 d = m.position_m - pose.position_m - ra;
        const Vec3 u = d / d.norm();
        w.col(i).head<3>() = u;
        w.col(i).tail<3>() = ra.cross(u);
    }
}

double grip_radius_m(const SpidarFrame& f) {
    double r = 0.0;
    for (const SpidarMotor& m : f.motors) r = std::max(r, m.grip_point_m.norm());
    return r;  // >= kMinGripRadius_m for a frame validate() accepts
}

SpidarCalibration calibrate(const SpidarFrame& f, std::span<const std::int32_t> counts) {
    SpidarCalibration c;
    const SpidarLengths l = string_lengths(f, SpidarPose{});
    for (std::size_t i = 0; i < c.offset.size(); ++i) {
        c.offset[i] = counts[i];
        c.reference_m[i] = l[i];
    }
    return c;
}

void lengths_from_counts(const SpidarFrame& f, const SpidarCalibration& c, std::span<const std::int32_t> counts,
                         SpidarLengths& out) {
    for (std::size_t i = 0; i < out.size(); ++i) {
        // the difference in 64 bits: two unwrapped 32-bit counts cannot overflow it
        const auto d = static_cast<std::int64_t>(counts[i]) - static_cast<std::int64_t>(c.offset[i]);
        out[i] = c.reference_m[i] + static_cast<double>(d) * f.motors[i].metres_per_count;
    }
}

std::string validate(const PoseSolverSettings& s) {
    std::ostringstream o;
    if (s.max_iterations < 1 || s.max_iterations > 1000)
        o << "max_iterations = " << s.max_iterations << ": expected 1..1000";
    else if (!(s.damping >= 0.0 && s.damping <= 1.0))
        o << "damping = " << s.damping << ": expected [0, 1]";
    else if (!(s.step_tolerance_m > 0.0 && s.step_tolerance_m < 1e-3))
        o << "step_tolerance_m = " << s.step_tolerance_m << ": expected (0, 1e-3) m";
    return o.str();
}

PoseSolveResult solve_pose(const SpidarFrame& f, const SpidarLengths& measured, SpidarPose& pose,
                           const PoseSolverSettings& s) {
    using Mat6 = Eigen::Matrix<double, 6, 6>;
    using Vec6 = Eigen::Matrix<double, 6, 1>;
    using Vec8 = Eigen::Matrix<double, kSpidarMotors, 1>;
    const double scale = grip_radius_m(f);  // rotation unknown = theta L (m)
    PoseSolveResult res;
    StructureMatrix w;
    Vec8 r;
    auto residual = [&](const SpidarPose& p) {
        const SpidarLengths l = string_lengths(f, p);
        for (int i = 0; i < kSpidarMotors; ++i) r[i] = l[static_cast<std::size_t>(i)] - measured[static_cast<std::size_t>(i)];
    };
    for (int k = 0; k < s.max_iterations; ++k) {
        structure_matrix(f, pose, w);
        w.bottomRows<3>() /= scale;  // J columns for theta L
        residual(pose);
        const Mat6 jtj = w * w.transpose();
        const Vec6 jtr = w * r;
        const Mat6 a = jtj + s.damping * Mat6::Identity();
        const Vec6 delta = a.ldlt().solve(jtr);
        ++res.iterations;
        if (!delta.allFinite()) {
            res.finite = false;
            break;
        }
        SpidarPose next;
        next.position_m = pose.position_m + delta.head<3>();
        next.orientation = (quat_exp(delta.tail<3>() / scale) * pose.orientation).normalized();
        if (!next.position_m.allFinite() || !next.orientation.coeffs().allFinite()) {
            res.finite = false;
            break;
        }
        pose = next;
        res.last_step_m = delta.norm();
        if (res.last_step_m < s.step_tolerance_m) {
            res.converged = true;
            break;
        }
    }
    residual(pose);
    res.residual_rms_m = std::sqrt(r.squaredNorm() / kSpidarMotors);
    if (!std::isfinite(res.residual_rms_m)) res.finite = false;
    return res;
}

}  // namespace oph::haptics
