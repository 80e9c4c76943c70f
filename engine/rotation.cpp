#include "engine/rotation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

#include "engine/group_kernel.hpp"

namespace oph {
namespace {

bool scale_of(const Mat3& A, double& scale) {
    scale = A.cwiseAbs().maxCoeff();
    return std::isfinite(scale) && scale > 0.0;
}

}  // namespace

RotationExtraction extract_rotation_iterative(const Mat3& A, Quat& q, int max_iterations,
                                              double tolerance_rad) {
    // the scalar path's kernel (engine/group_kernel_impl.hpp): the lanes of every SIMD path
    // of the step match it bit for bit
    double c[4] = {q.x(), q.y(), q.z(), q.w()};
    int iterations = 0;
    bool converged = false;
    kernels::scalar_kernel.extract(1, A.data(), c, max_iterations, tolerance_rad, &iterations, &converged);
    q = Quat(c[3], c[0], c[1], c[2]);
    return RotationExtraction{iterations, converged};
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
