#include "engine/rotation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

#include "engine/simd.hpp"

namespace oph {
namespace {

// Relative regulariser of the iteration's denominator, on A scaled to max |entry| = 1.
constexpr double kRelativeEpsilon = 1e-9;

bool scale_of(const Mat3& A, double& scale) {
    scale = A.cwiseAbs().maxCoeff();
    return std::isfinite(scale) && scale > 0.0;
}

}  // namespace

namespace {

// ---- the extraction kernel, written once for one lane (T = double) and for four
//      (T = simd::F4); every lane does the scalar code's operations in its order ----------

using simd::Mask;
using simd::select;

/// R(q) column-major into R[9], with q = (x, y, z, w): Eigen's toRotationMatrix, term by term.
template <class T>
void rotation_matrix(const T (&q)[4], T (&R)[9]) {
    const T tx = 2.0 * q[0], ty = 2.0 * q[1], tz = 2.0 * q[2];
    const T twx = tx * q[3], twy = ty * q[3], twz = tz * q[3];
    const T txx = tx * q[0], txy = ty * q[0], txz = tz * q[0];
    const T tyy = ty * q[1], tyz = tz * q[1], tzz = tz * q[2];
    R[0] = 1.0 - (tyy + tzz);  // (0,0)
    R[1] = txy + twz;          // (1,0)
    R[2] = txz - twy;          // (2,0)
    R[3] = txy - twz;          // (0,1)
    R[4] = 1.0 - (txx + tzz);  // (1,1)
    R[5] = tyz + twx;          // (2,1)
    R[6] = txz + twy;          // (0,2)
    R[7] = tyz - twx;          // (1,2)
    R[8] = 1.0 - (txx + tyy);  // (2,2)
}

/// Up to max_iterations warm-started steps on each lane (the scalar contract of
/// extract_rotation_iterative, lane by lane): A column-major, q = (x, y, z, w) updated in
/// place; iterations and converged per lane on return. A lane stops at its own exit
/// condition; the loop runs while any lane is still stepping.
template <class T>
void extraction_kernel(const T (&A)[9], T (&q)[4], int max_iterations, double tolerance_rad,
                       T& iterations, Mask<T>& converged) {
    // scale = max |A_jk|; a lane with a zero or non-finite A is left unchanged
    T scale = simd::abs_lanes(A[0]);
    Mask<T> finite = simd::is_finite(A[0]);
    for (int j = 1; j < 9; ++j) {
        scale = simd::max_lanes(scale, simd::abs_lanes(A[j]));
        finite = finite & simd::is_finite(A[j]);
    }
    Mask<T> active = finite & (scale > T(0.0));
    iterations = T(0.0);
    converged = active & (!active);  // all false
    // Thresholds relative to A's size (A itself is not rescaled: H scales as s, its
    // 2x2 minor as s², its determinant as s³).
    const T eps1 = kRelativeEpsilon * scale;
    const T eps2 = eps1 * scale;
    const T eps3 = eps2 * scale;
    const double tol2 = tolerance_rad * tolerance_rad;
    for (int it = 0; it < max_iterations && simd::any(active); ++it) {
        T R[9];
        rotation_matrix(q, R);
        // M = Rᵀ A (M_jk = column j of R · column k of A); f(δ) = tr(exp(-[δ]) M) ≈
        // tr M - δ·m - ½ δᵀ H δ with m the axial vector of M's antisymmetric part and
        // H = tr(M) I - sym(M). Dot products summed as Eigen's SSE2 reduction sums them,
        // (x0 y0 + x1 y1) + x2 y2, so the scalar path matches the Eigen code it replaced.
        T M[3][3];
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k)
                M[j][k] = (R[3 * j] * A[3 * k] + R[3 * j + 1] * A[3 * k + 1]) + R[3 * j + 2] * A[3 * k + 2];
        const T m0 = M[1][2] - M[2][1], m1 = M[2][0] - M[0][2], m2 = M[0][1] - M[1][0];
        const T tr = M[0][0] + M[1][1] + M[2][2];
        const T h00 = tr - M[0][0], h11 = tr - M[1][1], h22 = tr - M[2][2];
        const T h01 = -0.5 * (M[0][1] + M[1][0]);
        const T h02 = -0.5 * (M[0][2] + M[2][0]);
        const T h12 = -0.5 * (M[1][2] + M[2][1]);
        // cofactors of the symmetric H: the Sylvester test and the inverse at once
        const T c00 = h11 * h22 - h12 * h12;
        const T c01 = h02 * h12 - h01 * h22;
        const T c02 = h01 * h12 - h02 * h11;
        const T c11 = h00 * h22 - h02 * h02;
        const T c12 = h01 * h02 - h00 * h12;
        const T c22 = h00 * h11 - h01 * h01;
        const T det = h00 * c00 + h01 * c01 + h02 * c02;
        // Newton's step -H⁻¹ m where H is positive definite (near the maximum: quadratic
        // convergence); elsewhere the gradient step of Mueller et al. (2016), -m / |tr M|.
        // Both are formed and one is selected per lane (the other may be inf/NaN, unused).
        const Mask<T> newton = (h00 > eps1) & (c22 > eps2) & (det > eps3);
        const T fn = -1.0 / det;  // H⁻¹ = adj(H) / det
        const T fg = -1.0 / (simd::abs_lanes(tr) + eps1);
        const T d0 = select(newton, fn * (c00 * m0 + c01 * m1 + c02 * m2), m0 * fg);
        const T d1 = select(newton, fn * (c01 * m0 + c11 * m1 + c12 * m2), m1 * fg);
        const T d2 = select(newton, fn * (c02 * m0 + c12 * m1 + c22 * m2), m2 * fg);
        const T angle2 = (d0 * d0 + d1 * d1) + d2 * d2;
        iterations = select(active, T(it + 1.0), iterations);
        // a step below the tolerance (or NaN) is never applied: that lane is done
        const Mask<T> small = active & (!(angle2 >= T(tol2)));
        converged = select(small, simd::is_finite(angle2), converged);
        const Mask<T> apply = active & (!small);
        // body-frame update R <- R rot(δ) with the quaternion (1, δ/2) normalised: a turn
        // about δ by 2 atan(|δ|/2), equal to exp([δ]) to O(|δ|³), so Newton's fixed point
        // and its quadratic convergence are kept, without a sine or cosine.
        // p = q ⊗ (δ/2, 1), in the operation order of Eigen's SSE2 quaternion product.
        const T bx = 0.5 * d0, by = 0.5 * d1, bz = 0.5 * d2;
        const T& ax = q[0];
        const T& ay = q[1];
        const T& az = q[2];
        const T& aw = q[3];
        // (b_w = 1 exactly, so its products are the plain coefficients.)
        const T px = (aw * bx + ay * bz) - (az * by - ax);
        const T py = (aw * by + ay) + (az * bx - ax * bz);
        const T pz = (aw * bz - ay * bx) + (az + ax * by);
        const T pw = (aw - ay * by) - (az * bz + ax * bx);
        // normalised as Eigen does: p / sqrt(|p|²) when |p|² > 0
        const T n2 = (px * px + pz * pz) + (py * py + pw * pw);
        const T n = simd::sqrt_lanes(n2);
        const Mask<T> update = apply & (n2 > T(0.0));
        q[0] = select(update, px / n, q[0]);
        q[1] = select(update, py / n, q[1]);
        q[2] = select(update, pz / n, q[2]);
        q[3] = select(update, pw / n, q[3]);
        // quadratic convergence: after a step of size s the error is about s², so a step
        // below sqrt(tolerance) leaves the answer converged without another pass
        const Mask<T> done = apply & newton & (angle2 < T(tolerance_rad));
        converged = converged | done;
        active = apply & (!done);
    }
}

}  // namespace

RotationExtraction extract_rotation_iterative(const Mat3& A, Quat& q, int max_iterations,
                                              double tolerance_rad) {
    double a[9];
    for (int j = 0; j < 9; ++j) a[j] = A.data()[j];
    double c[4] = {q.x(), q.y(), q.z(), q.w()};
    double iterations = 0.0;
    bool converged = false;
    extraction_kernel<double>(a, c, max_iterations, tolerance_rad, iterations, converged);
    q = Quat(c[3], c[0], c[1], c[2]);
    RotationExtraction result;
    result.iterations = static_cast<int>(iterations);
    result.converged = converged;
    return result;
}

void extract_rotation_iterative_x4(const double (&A)[9][4], double (&q)[4][4], int max_iterations,
                                   double (&R)[9][4], int (&iterations)[4], bool (&converged)[4],
                                   double tolerance_rad) {
    using simd::F4;
    F4 a[9], c[4];
    for (int j = 0; j < 9; ++j) a[j] = F4::load(A[j]);
    for (int j = 0; j < 4; ++j) c[j] = F4::load(q[j]);
    F4 it;
    simd::M4 conv;
    extraction_kernel<F4>(a, c, max_iterations, tolerance_rad, it, conv);
    F4 r[9];
    rotation_matrix(c, r);
    for (int j = 0; j < 4; ++j) c[j].store(q[j]);
    for (int j = 0; j < 9; ++j) r[j].store(R[j]);
    double its[4];
    it.store(its);
    for (int l = 0; l < 4; ++l) {
        iterations[l] = static_cast<int>(its[l]);
        converged[l] = simd::lane(conv, l);
    }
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
