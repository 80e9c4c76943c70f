// Rotation part of a 3x3 matrix (the "R" of shape matching's A = R S).
#pragma once

#include "engine/math.hpp"

namespace oph {

/// Default stopping tolerance of the iterative extraction (rad).
inline constexpr double kRotationTolerance_rad = 1e-13;

/// Result of one bounded, warm-started extraction.
struct RotationExtraction {
    int iterations = 0;     ///< iterations actually taken (<= the bound)
    bool converged = false; ///< the last correction was below the tolerance
};

/// Iterative rotation extraction: maximises tr(Rᵀ A) over rotations R = R(q), warm-started
/// from q. Each iteration takes Newton's step on the rotation vector where the problem is
/// locally concave (quadratic convergence near the answer) and otherwise the gradient step
/// of Mueller, Bender, Chentanez & Macklin (MIG 2016), w = Σ_k r_k × a_k / |Σ_k r_k·a_k|
/// (linear, rate about 1/3 for an isotropic A, too slow for a 1 kHz budget alone).
/// At most max_iterations steps; stops when the step is below tolerance_rad. A is normalised by its largest entry first, so
/// eps is relative and the result is the same for a 2 mm and a 1 m group. q stays a unit
/// quaternion (det R = +1) for every input; a zero or non-finite A leaves q unchanged.
/// This is the variant used inside the physics step: bounded cost, no allocation.
RotationExtraction extract_rotation_iterative(const Mat3& A, Quat& q, int max_iterations,
                                              double tolerance_rad = kRotationTolerance_rad);

// The same extraction on many matrices at once, on every SIMD path (lanes across matrices,
// each bit-identical to extract_rotation_iterative): group_kernel(path).extract in
// engine/group_kernel.hpp.

/// Polar rotation through a 3x3 SVD with the reflection fix R = U diag(1,1,det(U V^T)) V^T:
/// the proper rotation closest to A for any A, including rank-deficient and inverted ones.
/// Returns identity for a zero or non-finite A.
Mat3 polar_rotation_svd(const Mat3& A);

/// Cold-start-safe extraction: the iterative method from q (identity if q is not given),
/// then a check that the result maximises trace(R^T A) (the iteration's fixed points also
/// include saddles, e.g. an exact 180 degree rotation seen from identity); on a saddle or
/// without convergence it falls back to polar_rotation_svd. Bounded cost.
Quat extract_rotation_robust(const Mat3& A, const Quat& warm_start = Quat::Identity());

}  // namespace oph
