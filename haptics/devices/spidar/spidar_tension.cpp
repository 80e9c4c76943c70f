#include "haptics/devices/spidar/spidar_tension.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>

namespace oph::haptics {

namespace {
using Mat8 = Eigen::Matrix<double, kSpidarMotors, kSpidarMotors>;
enum class Bound : unsigned char { Free, Lower, Upper };
}  // namespace

std::string validate(const TensionSettings& s) {
    std::ostringstream o;
    if (!(s.lambda_force > 0.0 && std::isfinite(s.lambda_force)))
        o << "lambda_force = " << s.lambda_force << ": expected > 0";
    else if (!(s.lambda_torque >= 0.0 && std::isfinite(s.lambda_torque)))
        o << "lambda_torque = " << s.lambda_torque << ": expected >= 0 (0 = 1/L^2)";
    else if (!(s.regularisation >= 0.0 && s.continuity >= 0.0 && s.regularisation + s.continuity > 0.0 &&
               std::isfinite(s.regularisation + s.continuity)))
        o << "regularisation = " << s.regularisation << ", continuity = " << s.continuity
          << ": expected both >= 0 with a positive sum (the problem must be strictly convex)";
    else if (s.max_iterations < 1 || s.max_iterations > 1000)
        o << "max_iterations = " << s.max_iterations << ": expected 1..1000";
    else if (!(s.feasible_force_N > 0.0 && s.feasible_torque_Nm > 0.0))
        o << "feasible_force_N, feasible_torque_Nm: expected > 0";
    return o.str();
}

void tension_quadratic(const StructureMatrix& w, const Vec3& f, const Vec3& tau, const Tensions& prev,
                       const TensionSettings& s, double radius, Mat8& h, Tensions& b) {
    const double lt = s.lambda_force;
    const double lr = s.lambda_torque > 0.0 ? s.lambda_torque : lt / (radius * radius);
    const auto d = w.topRows<3>();
    const auto m = w.bottomRows<3>();
    h.noalias() = 2.0 * lt * d.transpose() * d;
    h.noalias() += 2.0 * lr * m.transpose() * m;
    h.diagonal().array() += 2.0 * (s.regularisation * lt + s.continuity);
    b.noalias() = 2.0 * lt * d.transpose() * f;
    b.noalias() += 2.0 * lr * m.transpose() * tau;
    b += 2.0 * s.continuity * prev;
}

double kkt_violation(const Mat8& h, const Tensions& b, const Tensions& t, double lo, double hi, double at_bound) {
    const Tensions g = h * t - b;
    double v = 0.0;
    for (int i = 0; i < kSpidarMotors; ++i) {
        v = std::max({v, lo - t[i], t[i] - hi});
        if (t[i] <= lo + at_bound)
            v = std::max(v, -g[i]);  // at the lower bound: only g >= 0 is optimal
        else if (t[i] >= hi - at_bound)
            v = std::max(v, g[i]);   // at the upper bound: only g <= 0
        else
            v = std::max(v, std::abs(g[i]));
    }
    return v;
}

TensionResult solve_tensions(const StructureMatrix& w, const Vec3& f, const Vec3& tau, double lo, double hi,
                             const Tensions& prev, const TensionSettings& s, double radius) {
    Mat8 h;
    Tensions b;
    tension_quadratic(w, f, tau, prev, s, radius, h, b);
    // the multiplier tolerance, relative to the size of the gradient terms
    const double gtol = 1e-11 * (1.0 + h.diagonal().maxCoeff() * hi + b.cwiseAbs().maxCoeff());

    // start: the warm start clamped into the box; tensions on a bound are held there
    Tensions t = prev.cwiseMax(lo).cwiseMin(hi);
    if (!t.allFinite()) t.setConstant(lo);
    Bound state[kSpidarMotors];
    for (int i = 0; i < kSpidarMotors; ++i)
        state[i] = t[i] <= lo ? Bound::Lower : (t[i] >= hi ? Bound::Upper : Bound::Free);

    TensionResult res;
    res.converged = false;
    Mat8 a;
    Tensions rhs, x;
    for (int it = 0; it < s.max_iterations; ++it) {
        res.iterations = it + 1;
        // the equality subproblem: free rows of H, bound tensions moved to the right
        for (int i = 0; i < kSpidarMotors; ++i) {
            if (state[i] != Bound::Free) {
                a.row(i).setZero();
                a.col(i).setZero();
                a(i, i) = 1.0;
                rhs[i] = state[i] == Bound::Lower ? lo : hi;
            }
        }
        for (int i = 0; i < kSpidarMotors; ++i) {
            if (state[i] != Bound::Free) continue;
            double r = b[i];
            for (int j = 0; j < kSpidarMotors; ++j) {
                if (state[j] == Bound::Free) {
                    a(i, j) = h(i, j);
                } else {
                    a(i, j) = 0.0;
                    r -= h(i, j) * (state[j] == Bound::Lower ? lo : hi);
                }
            }
            rhs[i] = r;
        }
        x = a.llt().solve(rhs);
        // step from t towards x as far as the box allows
        double alpha = 1.0;
        int blocking = -1;
        for (int i = 0; i < kSpidarMotors; ++i) {
            if (state[i] != Bound::Free) continue;
            const double d = x[i] - t[i];
            if (x[i] < lo && d < 0.0) {
                const double ai = (lo - t[i]) / d;
                if (ai < alpha) alpha = ai, blocking = i;
            } else if (x[i] > hi && d > 0.0) {
                const double ai = (hi - t[i]) / d;
                if (ai < alpha) alpha = ai, blocking = i;
            }
        }
        if (blocking >= 0) {
            t += std::max(alpha, 0.0) * (x - t);
            const bool low = x[blocking] < lo;
            t[blocking] = low ? lo : hi;
            state[blocking] = low ? Bound::Lower : Bound::Upper;
            t = t.cwiseMax(lo).cwiseMin(hi);
            continue;
        }
        t = x;
        // the subproblem's optimum is inside the box: check the bound tensions' multipliers
        const Tensions g = h * t - b;
        int worst = -1;
        double worst_v = gtol;
        for (int i = 0; i < kSpidarMotors; ++i) {
            const double v = state[i] == Bound::Lower ? -g[i] : (state[i] == Bound::Upper ? g[i] : 0.0);
            if (v > worst_v) worst_v = v, worst = i;
        }
        if (worst < 0) {
            res.converged = true;
            break;
        }
        state[worst] = Bound::Free;
    }
    res.tension_N = t;
    const auto d = w.topRows<3>();
    const auto m = w.bottomRows<3>();
    res.force_N = d * t;
    res.torque_Nm = m * t;
    res.force_error_N = (res.force_N - f).norm();
    res.torque_error_Nm = (res.torque_Nm - tau).norm();
    res.feasible = res.force_error_N <= s.feasible_force_N && res.torque_error_Nm <= s.feasible_torque_Nm;
    return res;
}

}  // namespace oph::haptics
