#include <gtest/gtest.h>

#include <random>

#include "engine/rotation.hpp"

namespace oph {
namespace {

Mat3 random_rotation(std::mt19937_64& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    Quat q(n(rng), n(rng), n(rng), n(rng));
    return q.normalized().toRotationMatrix();
}

// A symmetric positive definite stretch with eigenvalues in [0.2, 5].
Mat3 random_stretch(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.2, 5.0);
    const Mat3 Q = random_rotation(rng);
    return Q * Vec3(u(rng), u(rng), u(rng)).asDiagonal() * Q.transpose();
}

void expect_proper_rotation(const Mat3& R) {
    ASSERT_TRUE(R.allFinite());
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Rotation, RecoversTenThousandRandomRotationsFromColdStart) {
    std::mt19937_64 rng(42);
    double worst = 0.0;
    for (int i = 0; i < 10000; ++i) {
        const Mat3 R = random_rotation(rng);
        const Mat3 A = R * random_stretch(rng);
        const Mat3 got = extract_rotation_robust(A).toRotationMatrix();
        worst = std::max(worst, (got - R).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9);
}

TEST(Rotation, WarmStartConvergesWithinTheBound) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < 1000; ++i) {
        const Mat3 R = random_rotation(rng);
        // isotropic-ish stretch, start 0.01 rad away: a physics step's warm start
        const Mat3 A = R * (Mat3::Identity() + 0.05 * random_stretch(rng));
        Quat q = quat_exp(0.01 * Vec3(n(rng), n(rng), n(rng)).normalized()) * Quat(R);
        const RotationExtraction r = extract_rotation_iterative(A, q, 8, 1e-12);
        EXPECT_LE(r.iterations, 8);
        EXPECT_TRUE(r.converged);
        EXPECT_LT((q.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-10);
    }
}

TEST(Rotation, BoundedIterationsAreRespected) {
    const Mat3 R = Eigen::AngleAxisd(2.5, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    Quat q = Quat::Identity();
    const RotationExtraction r = extract_rotation_iterative(R * Vec3(1, 0.3, 0.05).asDiagonal(), q, 2);
    EXPECT_EQ(r.iterations, 2);
    EXPECT_FALSE(r.converged);
    expect_proper_rotation(q.toRotationMatrix());
}

TEST(Rotation, HalfTurnFromIdentityIsNotASaddle) {
    // A = R_pi * (isotropic): the iteration's correction from identity is exactly zero.
    for (const Vec3& axis : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 1).normalized()}) {
        const Mat3 R = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
        const Mat3 got = extract_rotation_robust(R * 2.0).toRotationMatrix();
        expect_proper_rotation(got);
        EXPECT_LT((got - R).cwiseAbs().maxCoeff(), 1e-9);
    }
}

TEST(Rotation, DegenerateMatricesGiveProperRotations) {
    const Vec3 a(0.3, -1.2, 0.7), b(1.0, 0.5, -0.2), c(-0.4, 0.1, 0.9);
    const Mat3 cases[] = {
        Mat3::Zero(),                                      // empty group
        a * b.transpose(),                                 // collinear (rank 1)
        a * b.transpose() + c * a.transpose(),             // coplanar (rank 2)
        -Mat3::Identity(),                                 // inverted (det < 0)
        Vec3(1.0, 2.0, -3.0).asDiagonal().toDenseMatrix(), // one axis inverted
        Mat3::Constant(std::numeric_limits<double>::quiet_NaN()),
    };
    for (const Mat3& A : cases) {
        expect_proper_rotation(extract_rotation_robust(A).toRotationMatrix());
        expect_proper_rotation(polar_rotation_svd(A));
        Quat q = Quat::Identity();
        extract_rotation_iterative(A, q, 5);
        expect_proper_rotation(q.toRotationMatrix());
    }
    // one axis inverted: the closest rotation flips the two smallest-magnitude axes' signs
    const Mat3 R = polar_rotation_svd(Vec3(1.0, 2.0, -3.0).asDiagonal().toDenseMatrix());
    EXPECT_NEAR(R(2, 2), -1.0, 1e-12);
    EXPECT_NEAR(R(0, 0), -1.0, 1e-12);
    EXPECT_NEAR(R(1, 1), 1.0, 1e-12);
}

TEST(Rotation, ScaleOfTheGroupDoesNotChangeTheAnswer) {
    // A scales as m L²: a 2 mm, 8 g group vs a 1 m, 1000 kg one.
    std::mt19937_64 rng(3);
    for (int i = 0; i < 100; ++i) {
        const Mat3 R = random_rotation(rng);
        const Mat3 A = R * random_stretch(rng);
        const Quat start = quat_exp(Vec3(0.05, -0.03, 0.02)) * Quat(R);  // a warm start
        Quat q_small = start, q_big = start;
        extract_rotation_iterative(A * 3.2e-8, q_small, 20);
        extract_rotation_iterative(A * 1e3, q_big, 20);
        EXPECT_LT((q_small.coeffs() - q_big.coeffs()).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((q_small.toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT((extract_rotation_robust(A * 1e-15).toRotationMatrix() - R).cwiseAbs().maxCoeff(), 1e-9);
    }
}

}  // namespace
}  // namespace oph
