// The rotation extraction the physics step actually runs: group_kernel(path).extract's lanes
// (engine/group_kernel_impl.hpp, inside the group solve: L groups a call on each SIMD path, solver.rotation_iterations
// iterations warm-started from last step's R_G) and its one-lane twin
// extract_rotation_iterative, which engine/rotation.hpp promises it matches bit for bit.
// The reference is an independent polar decomposition through Eigen's JacobiSVD,
// R = U diag(1, 1, det(U Vᵀ)) Vᵀ, the rotation that maximises tr(Rᵀ A).
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/SVD>

#include "engine/group_kernel.hpp"
#include "engine/rotation.hpp"
#include "engine/simd_path.hpp"
#include "tests/support/test_support.hpp"

namespace oph {
namespace {

struct Svd {
    Mat3 R;          // the polar rotation (unique when the two smallest σ are not both 0
                     // and, for det A < 0, the smallest σ is simple)
    Vec3 sigma;      // singular values, descending
    double best = 0; // max over rotations of tr(Rᵀ A) = σ1 + σ2 + sign(det A) σ3
};

Svd reference(const Mat3& A) {
    const Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 U = svd.matrixU(), V = svd.matrixV();
    const double sign = (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    Svd s;
    s.R = U * Vec3(1.0, 1.0, sign).asDiagonal() * V.transpose();
    s.sigma = svd.singularValues();
    s.best = s.sigma(0) + s.sigma(1) + sign * s.sigma(2);
    return s;
}

struct Result {
    Quat q = Quat::Identity();
    int iterations = -1;
    bool converged = false;
};

Result scalar(const Mat3& A, const Quat& start, int max_iterations) {
    Result r;
    r.q = start;
    const RotationExtraction e = extract_rotation_iterative(A, r.q, max_iterations);
    r.iterations = e.iterations;
    r.converged = e.converged;
    return r;
}

/// The step's call on one SIMD path: the matrices extracted lanes at a time
/// (engine/group_kernel.hpp), so neighbours share registers.
std::vector<Result> batched(SimdPath path, const std::vector<Mat3>& A, const std::vector<Quat>& start,
                            int max_iterations) {
    const int n = static_cast<int>(A.size());
    std::vector<double> a(static_cast<std::size_t>(9 * n)), q(static_cast<std::size_t>(4 * n));
    std::vector<int> iterations(static_cast<std::size_t>(n));
    std::unique_ptr<bool[]> converged(new bool[static_cast<std::size_t>(n)]);
    for (int l = 0; l < n; ++l) {
        for (int j = 0; j < 9; ++j) a[static_cast<std::size_t>(9 * l + j)] = A[l].data()[j];  // column-major
        for (int c = 0; c < 4; ++c) q[static_cast<std::size_t>(4 * l + c)] = start[l].coeffs()(c);  // x, y, z, w
    }
    group_kernel(path).extract(n, a.data(), q.data(), max_iterations, kRotationTolerance_rad, iterations.data(),
                               converged.get());
    std::vector<Result> out(static_cast<std::size_t>(n));
    for (int l = 0; l < n; ++l) {
        out[l].q = Quat(q[4 * l + 3], q[4 * l], q[4 * l + 1], q[4 * l + 2]);
        out[l].iterations = iterations[l];
        out[l].converged = converged[l];
    }
    return out;
}

using test::supported_paths;

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same_bits(const Quat& a, const Quat& b) {
    for (int c = 0; c < 4; ++c)
        if (!same_bits(a.coeffs()(c), b.coeffs()(c))) return false;
    return true;
}

void expect_proper_rotation(const Quat& q) {
    ASSERT_TRUE(q.coeffs().allFinite()) << q.coeffs().transpose();
    const Mat3 R = q.toRotationMatrix();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-6);
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
}

Mat3 rotation(double angle_rad, const Vec3& axis) { return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix(); }

/// A well-conditioned, anisotropic stretch whose eigenvectors are along no axis used below.
Mat3 stretch() {
    const Mat3 Q = rotation(0.7, Vec3(0.3, -0.8, 0.5));
    return Q * Vec3(1.0, 1.7, 2.6).asDiagonal() * Q.transpose();
}

const Vec3 kAxes[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), Vec3(1, 1, 1), Vec3(1, -2, 3), Vec3(-0.2, 0.1, 1.0)};

// Cold start (identity) on A = R S, S anisotropic and well conditioned: the kernel reaches
// the polar rotation R within the bound, reports convergence, and stays a rotation.
TEST(StepRotationKernel, ColdStartReachesThePolarRotationOfKnownRotations) {
    constexpr int kBound = 12;  // measured worst: 9 (179 degrees)
    const double angles[] = {1e-9, 1e-4, 0.1, 0.5 * M_PI, 2.0, M_PI * 179.0 / 180.0};
    int worst_iterations = 0;
    for (const Vec3& axis : kAxes)
        for (double angle : angles) {
            const Mat3 R = rotation(angle, axis);
            const Mat3 A = R * stretch();
            ASSERT_LT((reference(A).R - R).cwiseAbs().maxCoeff(), 1e-12) << "the reference itself";
            const Result r = scalar(A, Quat::Identity(), kBound);
            SCOPED_TRACE(testing::Message() << "angle " << angle << " axis " << axis.transpose());
            expect_proper_rotation(r.q);
            EXPECT_TRUE(r.converged);
            EXPECT_LT((r.q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-10);
            worst_iterations = std::max(worst_iterations, r.iterations);
        }
    EXPECT_LE(worst_iterations, kBound);
    RecordProperty("worst_iterations", worst_iterations);
}

// Small rotations from identity are Newton's home ground: a handful of iterations.
TEST(StepRotationKernel, SmallAnglesConvergeQuadratically) {
    for (const Vec3& axis : kAxes)
        for (double angle : {1e-9, 1e-6, 1e-3, 1e-2}) {
            const Mat3 R = rotation(angle, axis);
            const Result r = scalar(R * stretch(), Quat::Identity(), 4);
            SCOPED_TRACE(angle);
            EXPECT_TRUE(r.converged);
            EXPECT_LE(r.iterations, 3);
            EXPECT_LT((r.q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-12);
        }
}

// A half turn about an axis that is not an eigenvector of S: identity is not stationary
// (Rᵀ A is not symmetric there), and the kernel reaches the half turn.
TEST(StepRotationKernel, HalfTurnFromIdentityWithAGenericStretch) {
    for (const Vec3& axis : kAxes) {
        const Mat3 R = rotation(M_PI, axis);
        const Mat3 A = R * stretch();
        const Result r = scalar(A, Quat::Identity(), 40);
        SCOPED_TRACE(axis.transpose());
        expect_proper_rotation(r.q);
        EXPECT_TRUE(r.converged);
        EXPECT_LT((r.q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-10);
    }
}

// The exact saddle engine/rotation.hpp documents: A = R_pi s (isotropic), seen from identity,
// has Rᵀ A symmetric, so the gradient (and any step) is exactly zero. The step never meets it
// (it warm-starts; reset_group_rotations uses extract_rotation_robust, which falls back to
// the SVD). What the kernel must still do: stay finite and a rotation, and not move.
TEST(StepRotationKernel, ExactHalfTurnSaddleStaysARotation) {
    for (const Vec3& axis : kAxes) {
        const Mat3 A = 2.0 * rotation(M_PI, axis);
        const Result r = scalar(A, Quat::Identity(), 10);
        expect_proper_rotation(r.q);
        EXPECT_TRUE(same_bits(r.q, Quat::Identity()));
        // and it is a saddle, not the answer: the half turn has the larger tr(Rᵀ A)
        EXPECT_LT(r.q.toRotationMatrix().cwiseProduct(A).sum(), reference(A).best - 1.0);
    }
}

// Rank-deficient and inverted moment matrices, warm-started near identity as a squashed
// group would be: always a proper rotation, and wherever the maximum of tr(Rᵀ A) is
// attained the kernel attains it (the rotation itself is not unique for rank 1).
TEST(StepRotationKernel, DegenerateMomentMatrices) {
    const Vec3 a(0.3, -1.2, 0.7), b(1.0, 0.5, -0.2), c(-0.4, 0.1, 0.9);
    const Mat3 Q1 = rotation(0.9, Vec3(1, 2, 0.5)), Q2 = rotation(-1.3, Vec3(-0.3, 1, 2));
    struct Case {
        const char* name;
        Mat3 A;
        bool unique;  // the polar rotation is unique
    };
    const Case cases[] = {
        {"rank 1 (collinear)", a * b.transpose(), false},
        {"rank 2 (coplanar)", a * b.transpose() + c * a.transpose(), true},
        {"inverted, det < 0", Q1 * Vec3(2.5, 1.5, -0.5).asDiagonal() * Q2.transpose(), true},
        {"inverted, one large negative axis", Q1 * Vec3(1.0, 2.0, -3.0).asDiagonal() * Q2.transpose(), true},
        {"flat and inverted", Q1 * Vec3(2.0, -1.0, 0.0).asDiagonal() * Q2.transpose(), true},
    };
    const Quat warm(rotation(0.05, Vec3(1, -1, 2)));
    for (const Case& k : cases) {
        SCOPED_TRACE(k.name);
        const Svd ref = reference(k.A);
        const Result r = scalar(k.A, warm, 100);
        expect_proper_rotation(r.q);
        EXPECT_TRUE(r.converged);
        EXPECT_NEAR(r.q.toRotationMatrix().cwiseProduct(k.A).sum(), ref.best, 1e-9 * ref.sigma(0));
        if (k.unique) {
            EXPECT_LT((r.q.toRotationMatrix() - ref.R).cwiseAbs().maxCoeff(), 1e-8);
        }
    }
}

// Inputs a rotation cannot be read from: a zero A (an unused lane, an empty group) and a
// non-finite one leave q exactly as it was, take no iteration and report no convergence;
// -I (every rotation's half turn is a maximum, identity a minimum) stays a rotation.
TEST(StepRotationKernel, ZeroNonFiniteAndFullyInvertedMatrices) {
    const Quat start(rotation(0.4, Vec3(1, 2, 3)));
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    Mat3 one_nan = stretch();
    one_nan(1, 2) = nan;
    Mat3 one_inf = stretch();
    one_inf(2, 0) = -inf;
    for (const Mat3& A : {Mat3::Zero().eval(), one_nan, one_inf, Mat3::Constant(nan).eval()}) {
        const Result r = scalar(A, start, 5);
        EXPECT_TRUE(same_bits(r.q, start));
        EXPECT_EQ(r.iterations, 0);
        EXPECT_FALSE(r.converged);
    }
    for (const Quat& from : {Quat::Identity(), start}) {
        const Result r = scalar(-Mat3::Identity(), from, 50);
        expect_proper_rotation(r.q);
    }
}

// A scales as m L² (a 2 mm group of a few mg up to a metre-sized one). Every threshold in
// the kernel scales with max |A_jk| (eps, eps², eps³ against H, its minor, its det), so a
// power-of-two scale changes no rounding: bit-identical results. Other scales agree to
// rounding, 1e-9 .. 1e9.
TEST(StepRotationKernel, ScaleOfAChangesNothing) {
    const Mat3 R = rotation(2.2, Vec3(0.4, -1, 0.3));
    const Mat3 A = R * stretch();
    // from 0.3 rad away (Newton's steps) and from identity, 2.2 rad away (gradient steps)
    for (const Quat& start : {Quat(rotation(0.3, Vec3(1, 0, 1)) * R), Quat::Identity()})
        for (int max_iterations : {1, 2, 3, 30}) {
            const Result base = scalar(A, start, max_iterations);
            for (int e : {-30, -10, 10, 30}) {
                const Result r = scalar(std::ldexp(1.0, e) * A, start, max_iterations);
                EXPECT_TRUE(same_bits(r.q, base.q)) << "2^" << e << " after " << max_iterations;
                EXPECT_EQ(r.iterations, base.iterations);
                EXPECT_EQ(r.converged, base.converged);
            }
        }
    const Result base = scalar(A, Quat::Identity(), 30);
    for (double s : {1e-9, 1e-6, 1e-3, 1e3, 1e6, 1e9}) {
        const Result r = scalar(s * A, Quat::Identity(), 30);
        SCOPED_TRACE(s);
        expect_proper_rotation(r.q);
        EXPECT_TRUE(r.converged);
        EXPECT_LT((r.q.coeffs() - base.q.coeffs()).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((r.q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-10);
        // the degenerate cases at scale too: finite and a rotation
        for (const Mat3& D : {Mat3(s * Vec3(0.3, -1.2, 0.7) * Vec3(1, 0.5, -0.2).transpose()), Mat3(-s * Mat3::Identity())})
            expect_proper_rotation(scalar(D, Quat::Identity(), 30).q);
    }
}

// The step's warm start: last step's answer is a fixed point. Once converged, one more
// call takes one iteration, applies nothing (the step is below the tolerance), and returns
// q bit for bit; started from the SVD's rotation it stays within rounding of it.
TEST(StepRotationKernel, ConvergedAnswerIsAFixedPointOfTheWarmStart) {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < 200; ++i) {
        const Quat truth = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
        const Mat3 S = stretch() + 0.3 * Mat3(Vec3(n(rng), n(rng), n(rng)).cwiseAbs().asDiagonal());
        const Mat3 A = truth.toRotationMatrix() * S;
        const Result first = scalar(A, Quat::Identity(), 60);
        ASSERT_TRUE(first.converged);
        const Result again = scalar(A, first.q, 1);
        EXPECT_TRUE(same_bits(again.q, first.q));
        EXPECT_TRUE(again.converged);
        EXPECT_EQ(again.iterations, 1);
        const Quat polar(reference(A).R);
        const Result from_svd = scalar(A, polar, 1);
        EXPECT_LT((from_svd.q.toRotationMatrix() - polar.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-12);
    }
}

// The step's use: one iteration a step from the last answer while the group turns by w a
// step. Newton's step converges at least quadratically, so the lag stays of order w² or
// smaller and never accumulates; measured about w³/4 here, bounded by w³. A first-order
// step (the gradient step alone, or a mis-scaled update) lags by order w.
TEST(StepRotationKernel, OneIterationAStepTracksATurningGroup) {
    const Mat3 S = stretch();
    for (double w : {0.001, 0.01, 0.05}) {
        Quat q = Quat::Identity();
        double worst = 0.0;
        for (int k = 1; k <= 200; ++k) {
            const Mat3 R = rotation(w * k, Vec3(0.2, 1.0, -0.4));
            q = scalar(R * S, q, 1).q;
            worst = std::max(worst, (q.toRotationMatrix() - R).cwiseAbs().maxCoeff());
        }
        SCOPED_TRACE(w);
        EXPECT_LT(worst, w * w * w);
    }
}

std::vector<std::pair<Mat3, Quat>> all_inputs() {
    std::vector<std::pair<Mat3, Quat>> v;
    const Quat warm(rotation(0.05, Vec3(1, -1, 2)));
    for (const Vec3& axis : kAxes)
        for (double angle : {1e-6, 0.5 * M_PI, M_PI * 179.0 / 180.0, M_PI}) {
            v.push_back({rotation(angle, axis) * stretch(), Quat::Identity()});
            v.push_back({2.0 * rotation(angle, axis), Quat::Identity()});
        }
    const Vec3 a(0.3, -1.2, 0.7), b(1.0, 0.5, -0.2), c(-0.4, 0.1, 0.9);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const Mat3& A : {Mat3(a * b.transpose()), Mat3(a * b.transpose() + c * a.transpose()), Mat3(-Mat3::Identity()),
                          Mat3(Vec3(1.0, 2.0, -3.0).asDiagonal()), Mat3::Zero().eval(), Mat3::Constant(nan).eval()}) {
        v.push_back({A, Quat::Identity()});
        v.push_back({A, warm});
    }
    for (double s : {1e-9, 1e9}) v.push_back({s * rotation(1.0, kAxes[4]) * stretch(), warm});
    return v;
}

// engine/rotation.hpp: "each lane bit-identical to the scalar call on its own matrix and
// quaternion", and R is R(q) of the updated q. Every input above, in every lane position,
// beside every kind of neighbour (a NaN lane, a zero lane, a slow one), at 1, 3 and 40
// iterations: q, iterations and converged bit-identical to the scalar call.
TEST(StepRotationKernel, BatchedLanesAreBitIdenticalToTheScalarCall) {
    const std::vector<std::pair<Mat3, Quat>> in = all_inputs();
    const int n = static_cast<int>(in.size());
    constexpr int kBatch = 8;  // the widest path's lanes
    for (SimdPath path : supported_paths()) {
        SCOPED_TRACE(simd_path_name(path));
        int mismatches = 0, checked = 0;
        for (int max_iterations : {1, 3, 40})
            for (int shift = 0; shift < kBatch; ++shift)
                for (int g0 = -shift; g0 < n; g0 += kBatch) {
                    std::vector<Mat3> A;
                    std::vector<Quat> q;
                    std::vector<int> index;
                    for (int l = 0; l < kBatch; ++l) {
                        index.push_back(((g0 + l) % n + n) % n);
                        A.push_back(in[index.back()].first);
                        q.push_back(in[index.back()].second);
                    }
                    const std::vector<Result> got = batched(path, A, q, max_iterations);
                    for (int l = 0; l < kBatch; ++l) {
                        const Result want = scalar(A[l], q[l], max_iterations);
                        ++checked;
                        const bool same = same_bits(got[l].q, want.q) && got[l].iterations == want.iterations &&
                                          got[l].converged == want.converged;
                        if (!same) ++mismatches;
                        EXPECT_TRUE(same) << "input " << index[l] << " lane " << l << " at " << max_iterations;
                    }
                }
        EXPECT_EQ(mismatches, 0) << "of " << checked;
    }
}

// A lane is not disturbed by its neighbours: the same lane input gives the same bits
// whatever sits in the others (here every other input in turn), on every path.
TEST(StepRotationKernel, BatchedLaneDoesNotDependOnItsNeighbours) {
    const std::vector<std::pair<Mat3, Quat>> in = all_inputs();
    const Mat3 A = rotation(2.0, kAxes[5]) * stretch();
    constexpr int kBatch = 8;
    for (SimdPath path : supported_paths()) {
        SCOPED_TRACE(simd_path_name(path));
        std::vector<Mat3> zeros(kBatch, Mat3::Zero());
        zeros[0] = A;
        const Result alone = batched(path, zeros, std::vector<Quat>(kBatch, Quat::Identity()), 40)[0];
        expect_proper_rotation(alone.q);
        for (const auto& [B, qb] : in)
            for (int l = 0; l < kBatch; ++l) {
                std::vector<Mat3> As(kBatch, B);
                std::vector<Quat> qs(kBatch, qb);
                As[l] = A;
                qs[l] = Quat::Identity();
                const Result r = batched(path, As, qs, 40)[l];
                EXPECT_TRUE(same_bits(r.q, alone.q));
                EXPECT_EQ(r.iterations, alone.iterations);
            }
    }
}

// ---- the centres' turn (GroupKernel::turn) ----------------------------------------------------

// The reference, one group after another: q_c <- quat_toward(q_c, R_G R̄_c, k') (math.hpp's
// scalar copy of engine/trig_series.inc: the normalised lerp on the short arc within 0.9999
// of the goal, else the slerp), the goal formed by Eigen's product.
void reference_turn(const std::vector<int>& centre, const std::vector<Quat>& group_q, const std::vector<Quat>& rest,
                    double k, std::vector<Quat>& q) {
    for (std::size_t g = 0; g < centre.size(); ++g) {
        Quat& qc = q[static_cast<std::size_t>(centre[g])];
        qc = quat_toward(qc, group_q[g] * rest[static_cast<std::size_t>(centre[g])], k);
    }
}

struct TurnCase {
    std::vector<int> centre;
    std::vector<Quat> group_q, rest, q;
    double k;
};

// A batch with a shared centre goes back to the caller, as step.cpp hands it to its scalar turn.
void turn_back(void* user, int g) {
    TurnCase& c = *static_cast<TurnCase*>(user);
    std::vector<Quat> one(c.q);
    reference_turn({c.centre[static_cast<std::size_t>(g)]}, {c.group_q[static_cast<std::size_t>(g)]}, c.rest, c.k, one);
    c.q[static_cast<std::size_t>(c.centre[static_cast<std::size_t>(g)])] = one[static_cast<std::size_t>(c.centre[static_cast<std::size_t>(g)])];
}

// Every path's turn equals the reference bit for bit: turns small (the lerp) and large (the
// slerp, in the lanes too) mixed in a batch, goals on the far arc (flipped), groups sharing a
// centre (the batch handed back whole, in order), and counts that leave a short last batch.
TEST(StepCentreTurn, EveryPathTurnsTheCentresAsTheScalarLoopBitForBit) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto random_quat = [&] { return Quat(u(rng), u(rng), u(rng), u(rng)).normalized(); };
    const auto near_quat = [&](const Quat& q, double angle) {  // q turned by up to `angle` rad
        const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
        return (Quat(Eigen::AngleAxisd(angle * (0.5 + 0.5 * u(rng)), axis)) * q).normalized();
    };
    for (int groups : {1, 7, 8, 13, 40}) {
        for (bool share : {false, true}) {
            TurnCase base;
            const int particles = groups + 3;
            for (int i = 0; i < particles; ++i) {
                base.rest.push_back(random_quat());
                base.q.push_back(random_quat());
            }
            for (int g = 0; g < groups; ++g) base.centre.push_back(share && g % 5 == 3 ? g - 1 : g + 1);  // g and g - 2 share g - 1
            int lerps = 0, slerps = 0, flipped = 0;
            for (int g = 0; g < groups; ++g) {
                // R_G such that R_G R̄_c lies within 0.5 degree of q_c (the lerp), or 5-10 or 89-178
                // degrees off (the slerp)
                const int c = base.centre[static_cast<std::size_t>(g)];
                const double angle = g % 3 == 2 ? (g % 2 == 1 ? 3.1 : 0.17) : 0.009;
                Quat goal = near_quat(base.q[static_cast<std::size_t>(c)], angle);
                if (g % 4 == 1) goal.coeffs() = -goal.coeffs();  // the same turn on the far arc
                base.group_q.push_back((goal * base.rest[static_cast<std::size_t>(c)].conjugate()).normalized());
                const double d = std::abs(base.q[static_cast<std::size_t>(c)].dot(goal));
                (d > 0.9999 ? lerps : slerps) += 1;
                flipped += g % 4 == 1 ? 1 : 0;
            }
            EXPECT_GT(lerps, 0);
            if (groups > 2) {
                EXPECT_GT(slerps, 0);
                EXPECT_GT(flipped, 0);  // some goals on the far arc
            }
            base.k = 0.37;
            std::vector<Quat> want = base.q;
            reference_turn(base.centre, base.group_q, base.rest, base.k, want);
            for (SimdPath path : supported_paths()) {
                SCOPED_TRACE(std::string(simd_path_name(path)) + " groups " + std::to_string(groups) + (share ? " shared" : ""));
                TurnCase c = base;
                CentreTurnArgs a;
                a.groups = groups;
                a.centre = c.centre.data();
                a.group_q = c.group_q.data()->coeffs().data();
                a.rest_orientation = c.rest.data()->coeffs().data();
                a.orientation = c.q.data()->coeffs().data();
                a.k_lin = c.k;
                a.scalar_turn = &turn_back;
                a.user = &c;
                group_kernel(path).turn(a);
                for (int i = 0; i < particles; ++i)
                    EXPECT_TRUE(same_bits(c.q[static_cast<std::size_t>(i)], want[static_cast<std::size_t>(i)]))
                        << "particle " << i << ": " << c.q[static_cast<std::size_t>(i)].coeffs().transpose() << " vs "
                        << want[static_cast<std::size_t>(i)].coeffs().transpose();
            }
        }
    }
}

// Every path's per-particle moments A_i = R(q_i) moment_rest_i (the group solve gathers them
// for each member) equal a plain loop's bit for bit: R(q) by Eigen's toRotationMatrix, each
// column's rows 0-1 summed (R_r0 v_0 + R_r1 v_1) + R_r2 v_2 and row 2 R_20 v_0 + (R_21 v_1 +
// R_22 v_2), with counts that leave a short last block; nothing past the n-th is written.
TEST(StepMoments, EveryPathFormsTheParticleMomentsAsAPlainLoopBitForBit) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int n : {1, 3, 7, 8, 9, 13, 40}) {
        std::vector<Quat> q;
        std::vector<Mat3> rest, want;
        for (int i = 0; i < n; ++i) {
            q.push_back(Quat(u(rng), u(rng), u(rng), u(rng)).normalized());
            Mat3 m;
            for (int j = 0; j < 9; ++j) m.data()[j] = 1e-6 * u(rng);
            rest.push_back(m);
            const Mat3 R = q.back().toRotationMatrix();
            Mat3 a;
            for (int c = 0; c < 3; ++c) {
                const Vec3 v = m.col(c);
                for (int r = 0; r < 2; ++r) a(r, c) = (R(r, 0) * v(0) + R(r, 1) * v(1)) + R(r, 2) * v(2);
                a(2, c) = R(2, 0) * v(0) + (R(2, 1) * v(1) + R(2, 2) * v(2));
            }
            want.push_back(a);
        }
        for (SimdPath path : supported_paths()) {
            SCOPED_TRACE(std::string(simd_path_name(path)) + " n " + std::to_string(n));
            std::vector<Mat3> got(static_cast<std::size_t>(n) + 1, Mat3::Constant(-7.0));  // one past the end
            group_kernel(path).moments(n, q.data()->coeffs().data(), rest.data()->data(), got.data()->data());
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < 9; ++j)
                    EXPECT_TRUE(same_bits(got[static_cast<std::size_t>(i)].data()[j], want[static_cast<std::size_t>(i)].data()[j]))
                        << "particle " << i << " entry " << j;
            EXPECT_TRUE(got[static_cast<std::size_t>(n)] == Mat3::Constant(-7.0)) << "written past the last particle";
        }
    }
}

}  // namespace
}  // namespace oph
