#include "engine/rotation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

namespace oph {
namespace {

// Relative regulariser of the iteration's denominator, on A scaled to max |entry| = 1.
constexpr double kRelativeEpsilon = 1e-9;

bool scale_of(const Mat3& A, double& scale) {
    scale = A.cwiseAbs().maxCoeff();
    return std::isfinite(scale) && scale > 0.0;
}

}  // namespace

RotationExtraction extract_rotation_iterative(const Mat3& A, Quat& q, int max_iterations,
                                              double tolerance_rad) {
    RotationExtraction result;
    double scale = 0.0;
    if (!scale_of(A, scale)) return result;
    // Thresholds relative to A's size (A itself is not rescaled: H scales as s, its
    // 2x2 minor as s², its determinant as s³).
    const double eps1 = kRelativeEpsilon * scale;
    const double eps2 = eps1 * scale;
    const double eps3 = eps2 * scale;
    for (int it = 0; it < max_iterations; ++it) {
        const Mat3 R = q.toRotationMatrix();
        // M = Rᵀ A; f(δ) = tr(exp(-[δ]) M) ≈ tr M - δ·m - ½ δᵀ H δ with m the axial vector
        // of M's antisymmetric part and H = tr(M) I - sym(M).
        const Mat3 M = R.transpose() * A;
        const Vec3 m(M(1, 2) - M(2, 1), M(2, 0) - M(0, 2), M(0, 1) - M(1, 0));
        const double tr = M(0, 0) + M(1, 1) + M(2, 2);
        const double h00 = tr - M(0, 0), h11 = tr - M(1, 1), h22 = tr - M(2, 2);
        const double h01 = -0.5 * (M(0, 1) + M(1, 0));
        const double h02 = -0.5 * (M(0, 2) + M(2, 0));
        const double h12 = -0.5 * (M(1, 2) + M(2, 1));
        // cofactors of the symmetric H: the Sylvester test and the inverse at once
        const double c00 = h11 * h22 - h12 * h12;
        const double c01 = h02 * h12 - h01 * h22;
        const double c02 = h01 * h12 - h02 * h11;
        const double c11 = h00 * h22 - h02 * h02;
        const double c12 = h01 * h02 - h00 * h12;
        const double c22 = h00 * h11 - h01 * h01;
        const double det = h00 * c00 + h01 * c01 + h02 * c02;
        // Newton's step -H⁻¹ m where H is positive definite (near the maximum: quadratic
        // convergence); elsewhere the gradient step of Mueller et al. (2016), -m / |tr M|.
        const bool newton = h00 > eps1 && c22 > eps2 && det > eps3;
        Vec3 delta;
        if (newton) {
            const double f = -1.0 / det;  // H⁻¹ = adj(H) / det
            delta = f * Vec3(c00 * m.x() + c01 * m.y() + c02 * m.z(),
                             c01 * m.x() + c11 * m.y() + c12 * m.z(),
                             c02 * m.x() + c12 * m.y() + c22 * m.z());
        } else {
            delta = m * (-1.0 / (std::abs(tr) + eps1));
        }
        const double angle2 = delta.squaredNorm();
        result.iterations = it + 1;
        if (!(angle2 >= tolerance_rad * tolerance_rad)) {  // also catches NaN: never applied
            result.converged = std::isfinite(angle2);
            break;
        }
        // body-frame update R <- R rot(δ) with the quaternion (1, δ/2) normalised: a turn
        // about δ by 2 atan(|δ|/2), equal to exp([δ]) to O(|δ|³), so Newton's fixed point
        // and its quadratic convergence are kept, without a sine or cosine
        q = (q * Quat(1.0, 0.5 * delta.x(), 0.5 * delta.y(), 0.5 * delta.z())).normalized();
        // quadratic convergence: after a step of size s the error is about s², so a step
        // below sqrt(tolerance) leaves the answer converged without another pass
        if (newton && angle2 < tolerance_rad) {
            result.converged = true;
            break;
        }
    }
    return result;
}

Mat3 polar_rotation_svd(const Mat3& A) {
    double scale = 0.0;
    if (!scale_of(A, scale)) return Mat3::Identity();
    const Eigen::JacobiSVD<Mat3> svd(A / scale, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Mat3 U = svd.matrixU();
    const Mat3 V = svd.matrixV();
    Mat3 D = Mat3::Identity();
    D(2, 2) = (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    return U * D * V.transpose();
}

Quat extract_rotation_robust(const Mat3& A, const Quat& warm_start) {
    Quat q = warm_start.normalized();
    if (!q.coeffs().allFinite()) q = Quat::Identity();
    double scale = 0.0;
    if (!scale_of(A, scale)) return q;
    const RotationExtraction r = extract_rotation_iterative(A, q, 64, 1e-15);
    // A maximum of trace(R^T A) over rotations has S = R^T A symmetric with
    // lambda_i + lambda_j >= 0 for every pair of eigenvalues (else a rotation by pi about
    // the plane of that pair increases the trace): check it on the normalised S.
    const Mat3 S = q.toRotationMatrix().transpose() * (A / scale);
    const Mat3 Ssym = 0.5 * (S + S.transpose());
    Eigen::SelfAdjointEigenSolver<Mat3> eig;
    eig.computeDirect(Ssym, Eigen::EigenvaluesOnly);
    const Vec3 l = eig.eigenvalues();  // ascending
    const bool is_maximum = l(0) + l(1) >= -1e-9;
    const bool symmetric = (S - S.transpose()).cwiseAbs().maxCoeff() <= 1e-9;
    if (r.converged && is_maximum && symmetric) return q;
    Quat polar(polar_rotation_svd(A));
    return polar.normalized();
}

}  // namespace oph
