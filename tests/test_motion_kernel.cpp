// The particles' prediction and integration on each SIMD path's lanes (group_kernel(path)
// .predict and .integrate, engine/group_kernel_impl.hpp) against the scalar step's formulas
// written here with Eigen and engine/math.hpp's quat_exp and quat_log_short, bit for bit:
// turns in each of quat_exp's branches (the series' first terms, the series, libm's far
// branch, which a lane hands back), quat_log_short's (a tiny turn, the short series, the
// full atan, a quaternion on the far arc), a non-finite angular velocity, and counts that
// leave a short last block.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "engine/group_kernel.hpp"
#include "engine/math.hpp"
#include "engine/simd_path.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same_bits(const Vec3& a, const Vec3& b) {
    return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}
bool same_bits(const Quat& a, const Quat& b) {
    for (int c = 0; c < 4; ++c)
        if (!same_bits(a.coeffs()(c), b.coeffs()(c))) return false;
    return true;
}

using test::supported_paths;

struct Particles {
    std::vector<Vec3> x, v, omega, p;
    std::vector<Quat> q, pq;
    double h = 1e-3;
    int handed_back = 0;  // predictions the kernel handed to the scalar code
};

// The scalar step's prediction of particle i (engine/step.cpp).
void reference_predict(Particles& s, int i) {
    const auto k = static_cast<std::size_t>(i);
    s.p[k] = s.x[k] + s.h * s.v[k];
    s.pq[k] = (quat_exp(s.h * s.omega[k]) * s.q[k]).normalized();
}
void handed_back(void* user, int i) {
    Particles& s = *static_cast<Particles*>(user);
    reference_predict(s, i);
    ++s.handed_back;
}
void reference_integrate(Particles& s, int i) {
    const auto k = static_cast<std::size_t>(i);
    const double inv_h = 1.0 / s.h;
    s.v[k] = (s.p[k] - s.x[k]) * inv_h;
    s.x[k] = s.p[k];
    s.omega[k] = quat_log_short(s.pq[k] * s.q[k].conjugate()) * inv_h;
    s.q[k] = s.pq[k];
}

ParticleMotionArgs args_for(Particles& s) {
    ParticleMotionArgs a;
    a.n = static_cast<int>(s.x.size());
    a.h = s.h;
    a.inv_h = 1.0 / s.h;
    a.x = s.x.data()->data();
    a.v = s.v.data()->data();
    a.q = s.q.data()->coeffs().data();
    a.omega = s.omega.data()->data();
    a.p = s.p.data()->data();
    a.pq = s.pq.data()->coeffs().data();
    a.scalar_predict = &handed_back;
    a.user = &s;
    return a;
}

// Particle i's angular speed (rad/s at h = 1 ms) picks quat_exp's branch: i % 5 == 0 below
// the first terms' 2e-4 rad a step, 1 and 2 in the series (0.02 and 2.5 rad), 3 beyond pi
// (libm), 4 the series near its end (3.1 rad); one particle's is NaN when `with_nan`.
Particles make_particles(int n, bool with_nan, std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double speeds[5] = {0.05, 20.0, 2500.0, 4000.0, 3100.0};
    Particles s;
    for (int i = 0; i < n; ++i) {
        s.x.emplace_back(u(rng), u(rng), u(rng));
        s.v.push_back(0.3 * Vec3(u(rng), u(rng), u(rng)));
        s.omega.push_back(speeds[i % 5] * Vec3(u(rng), u(rng), u(rng)).normalized());
        s.q.push_back(Quat(u(rng), u(rng), u(rng), u(rng)).normalized());
    }
    if (with_nan && n > 2) s.omega[2].y() = std::numeric_limits<double>::quiet_NaN();
    s.p.assign(static_cast<std::size_t>(n), Vec3::Zero());
    s.pq.assign(static_cast<std::size_t>(n), Quat::Identity());
    return s;
}

TEST(StepMotion, EveryPathPredictsAsTheScalarStepBitForBit) {
    std::mt19937 rng(17);
    for (int n : {1, 3, 7, 8, 13, 40}) {
        for (bool with_nan : {false, true}) {
            const Particles base = make_particles(n, with_nan, rng);
            Particles want = base;
            for (int i = 0; i < n; ++i) reference_predict(want, i);
            for (SimdPath path : supported_paths()) {
                const GroupKernel& kernel = group_kernel(path);
                if (kernel.predict == nullptr) {
                    continue;  // the step's scalar loop serves
                }
                SCOPED_TRACE(std::string(simd_path_name(path)) + " n " + std::to_string(n) + (with_nan ? " NaN" : ""));
                Particles got = base;
                kernel.predict(args_for(got));
                // libm's branch, and only it, went to the scalar code: each particle with
                // i % 5 == 3 (a half angle of 2 rad) and the NaN one, not their blocks
                int beyond = 0;
                for (int i = 0; i < n; ++i) beyond += i % 5 == 3 || (with_nan && i == 2) ? 1 : 0;
                EXPECT_EQ(got.handed_back, beyond);
                for (int i = 0; i < n; ++i) {
                    const auto k = static_cast<std::size_t>(i);
                    EXPECT_TRUE(same_bits(got.p[k], want.p[k])) << "particle " << i;
                    EXPECT_TRUE(same_bits(got.pq[k], want.pq[k]))
                        << "particle " << i << ": " << got.pq[k].coeffs().transpose() << " vs " << want.pq[k].coeffs().transpose();
                }
            }
        }
    }
}

// The turn q* q̄ of each particle picks quat_log_short's branch: i % 4 == 0 tiny (below 1e-12
// of sine), 1 below the short series' z = 1e-3 (4e-3 rad), 2 the full atan (1.3 rad), 3 on
// the far arc (q* = -(the turn) q, w < 0).
TEST(StepMotion, EveryPathIntegratesAsTheScalarStepBitForBit) {
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double angles[4] = {1e-13, 4e-3, 1.3, 0.7};
    for (int n : {1, 3, 7, 8, 13, 40}) {
        Particles base = make_particles(n, false, rng);
        for (int i = 0; i < n; ++i) {
            const auto k = static_cast<std::size_t>(i);
            const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
            base.p[k] = base.x[k] + Vec3(u(rng), u(rng), u(rng)) * 1e-4;
            base.pq[k] = (Quat(Eigen::AngleAxisd(angles[i % 4], axis)) * base.q[k]).normalized();
            if (i % 4 == 3) base.pq[k].coeffs() = -base.pq[k].coeffs();
        }
        Particles want = base;
        for (int i = 0; i < n; ++i) reference_integrate(want, i);
        for (SimdPath path : supported_paths()) {
            const GroupKernel& kernel = group_kernel(path);
            if (kernel.integrate == nullptr) continue;
            SCOPED_TRACE(std::string(simd_path_name(path)) + " n " + std::to_string(n));
            Particles got = base;
            kernel.integrate(args_for(got));
            for (int i = 0; i < n; ++i) {
                const auto k = static_cast<std::size_t>(i);
                EXPECT_TRUE(same_bits(got.x[k], want.x[k])) << "particle " << i;
                EXPECT_TRUE(same_bits(got.v[k], want.v[k])) << "particle " << i;
                EXPECT_TRUE(same_bits(got.q[k], want.q[k])) << "particle " << i;
                EXPECT_TRUE(same_bits(got.omega[k], want.omega[k]))
                    << "particle " << i << ": " << got.omega[k].transpose() << " vs " << want.omega[k].transpose();
            }
        }
    }
}

// The wide paths have the lanes (the gate of this file's comparisons: a path without them
// would skip every check above).
TEST(StepMotion, TheWidePathsPredictAndIntegrateOnTheirLanes) {
    for (SimdPath path : supported_paths()) {
        const GroupKernel& kernel = group_kernel(path);
        if (kernel.lanes < 4) continue;
        EXPECT_NE(kernel.predict, nullptr) << simd_path_name(path);
        EXPECT_NE(kernel.integrate, nullptr) << simd_path_name(path);
    }
}

}  // namespace
}  // namespace oph
