// The shape-matching group solve of one projection (method.md §1), the hot loop of the
// step: for every group g, its centre of mass c = Σ w_i p_i / M, its moment matrix
// A = Σ (A_i + w_i (p_i - c)(x̄_i - c̄)ᵀ), the rotation R_G extracted from A (warm-started,
// bounded: engine/rotation.hpp), and the goals R_G (x̄_i - c̄) + c added into the members'
// goal sums.
//
// It is written once (engine/group_kernel_impl.hpp) over a lane type and compiled once per
// SimdPath, each in its own translation unit with that path's flags (engine/CMakeLists
// rules in the top-level CMakeLists.txt): groups run L at a time, one per lane, members
// slot by slot from a structure-of-arrays layout padded to L (GroupLayoutView). Every lane
// performs exactly the scalar path's IEEE operations in the same order (no FMA:
// -ffp-contract=off), and the goals are added into the sums group by group in group order,
// so every path gives bit-identical results.
//
// Only plain data crosses this header: the kernel units include nothing else of the
// engine (an inline function compiled with -mavx2 must never be linked into the baseline).
#pragma once

#include <cstdint>

namespace oph {

enum class SimdPath;

/// Groups laid out for L lanes: batch b holds groups b L .. b L + L - 1 (lanes past the
/// last group are empty) and slots batch_slots[b] .. batch_slots[b + 1]; slot s holds, in
/// lane l, the s-th member of that lane's group, or padding (valid 0) past its end.
/// Arrays indexed [s L + l] unless noted.
struct GroupLayoutView {
    int lanes = 1;
    int groups = 0;
    int particles = 0;
    int batches = 0;
    const int* batch_slots = nullptr;       ///< batches + 1 entries
    const std::uint8_t* batch_full = nullptr;  ///< per batch: 1 when no slot is padding
    const int* member = nullptr;            ///< particle index (0 in padding)
    const std::int32_t* index3 = nullptr;   ///< 3 member: p's first double
    const std::int32_t* index9 = nullptr;   ///< 9 member: A_i's first double
    const std::int64_t* valid = nullptr;    ///< ~0 for a member, 0 for padding
    const double* weight = nullptr;         ///< w_i = m_i / n_i (kg), 0 in padding
    const double* rest = nullptr;           ///< x̄_i - c̄ (m), [(s 3 + d) L + l], 0 in padding
    const double* group_mass = nullptr;     ///< M (kg), [b L + l], 1 in empty lanes
    /// CSR over particles: particle i's goals are at scratch + goal_cells[k] for k in
    /// goal_offsets[i] .. goal_offsets[i + 1], in group order (cell s 3 L + l: slot s, lane l)
    const int* goal_offsets = nullptr;
    const int* goal_cells = nullptr;
};

/// The particle data one projection's group solve reads and writes. Each member's ellipsoid
/// moment A_i = R(q_i) moment_rest_i is gathered from `moment`, which moments() fills for
/// every particle first (once a particle, not once a member: each is in about 9 groups).
struct GroupSolveArgs {
    /// n x 3 predicted positions p_i (m): read by every group, then each moved toward the
    /// mean of its goals by k', p_i += k' (ḡ_i - p_i) (method.md §1), in particle order
    double* p = nullptr;
    const double* moment = nullptr;       ///< n x 9 A_i, column-major (kg m²)
    const double* inv_group_count = nullptr;  ///< n: 1 / the groups particle i is in
    double k_lin = 1.0;              ///< k' in (0, 1]
    double* group_q = nullptr;       ///< groups x 4 R_G as (x, y, z, w): warm start in, R_G out
    double* scratch = nullptr;            ///< slots x 3 x L doubles: each member's p_i, then its goal
    int rotation_iterations = 1;     ///< bound per group
    double tolerance_rad = 1e-13;
};

/// The centre turn of one projection (method.md §1): for each group g in order, its centre
/// particle's orientation q_c turned toward the goal R_G ⊗ R̄_c by k' on the short arc
/// (engine/trig_series.inc's turn_short_arc: the normalised lerp within about 1.6 degrees,
/// else the slerp), L consecutive groups at a time. Every lane of a batch in which two groups
/// share a centre is handed to `scalar_turn` instead, in group order and before the next
/// batch is read, so the result is the scalar loop's.
struct CentreTurnArgs {
    int groups = 0;
    const int* centre = nullptr;            ///< groups: the particle group g turns
    const double* group_q = nullptr;        ///< groups x 4 R_G (x, y, z, w)
    const double* rest_orientation = nullptr;  ///< n x 4 R̄_i (x, y, z, w)
    double* orientation = nullptr;          ///< n x 4 q_i* (x, y, z, w), turned in place
    double k_lin = 0.0;                     ///< k' in (0, 1)
    void (*scalar_turn)(void* user, int group) = nullptr;
    void* user = nullptr;
};

/// The particles' prediction and integration (method.md §1, steps 1 and 3), L consecutive
/// particles at a time, each lane performing the scalar step's operations in its order
/// (engine/step.cpp, engine/math.hpp's quat_exp and quat_log_short: Eigen's SSE2 quaternion
/// product and normalisation, the series of engine/trig_series.inc):
/// - predict: p = x + h v, q* = (exp(h ω) ⊗ q) normalised. A lane whose half angle
///   h |ω| / 2 exceeds pi / 2 (or is not finite: libm's sin and cos serve there) is predicted
///   again, after its block, by `scalar_predict`, that particle alone;
/// - integrate: v = (p - x) / h as (p - x) (1 / h), x = p, ω = log_short(q* ⊗ q̄) (1 / h),
///   q = q*.
/// Positions and velocities n x 3, orientations n x 4 (x, y, z, w).
struct ParticleMotionArgs {
    int n = 0;
    double h = 0.0;      ///< the substep (s)
    double inv_h = 0.0;  ///< 1 / h (1/s), as the scalar step forms it
    double* x = nullptr;      ///< positions x_i (m)
    double* v = nullptr;      ///< velocities v_i (m/s)
    double* q = nullptr;      ///< orientations q_i
    double* omega = nullptr;  ///< angular velocities ω_i (rad/s)
    double* p = nullptr;      ///< predicted positions p_i (m)
    double* pq = nullptr;     ///< predicted orientations q_i*
    void (*scalar_predict)(void* user, int i) = nullptr;
    void* user = nullptr;
};

/// The blend's skin laid out S = stride lanes wide (engine/skin_layout.hpp): batch b holds
/// vertices b S .. b S + S - 1 and slots batch_slots[b] .. batch_slots[b + 1]; slot s holds,
/// in lane l, that vertex's s-th influence in the model's order, or padding (valid 0) past
/// its end. Arrays indexed [s S + l]; offset [(s 3 + d) S + l]. A kernel of L lanes (L
/// divides S) reads each batch as S / L blocks.
struct SkinLayoutView {
    int stride = 8;
    int vertices = 0;
    int batches = 0;
    const int* batch_slots = nullptr;
    const std::uint8_t* batch_full = nullptr;
    const std::int32_t* index12 = nullptr;  ///< 12 j: the influencing particle's frame
    const std::int64_t* valid = nullptr;
    const double* weight = nullptr;         ///< w_k, 0 in padding
    const double* offset = nullptr;         ///< R̄_jᵀ (v̄ - x̄_j) (m)
};

/// One path's kernels. solve returns the extraction iterations summed over the groups.
/// extract: count independent warm-started extractions (extract_rotation_iterative's
/// contract), A count x 9 column-major, q count x 4 in place, lanes at a time.
/// moments: A_i of n particles from q (n x 4) and moment_rest (n x 9) into moment (n x 9).
struct GroupKernel {
    int lanes = 1;
    long (*solve)(const GroupLayoutView&, const GroupSolveArgs&) = nullptr;
    void (*extract)(int count, const double* A, double* q, int max_iterations, double tolerance_rad,
                    int* iterations, bool* converged) = nullptr;
    void (*moments)(int n, const double* q, const double* moment_rest, double* moment) = nullptr;
    /// The blend (method.md §2): v = Σ_k w_k (x_j + R_j o_k) of every vertex, the terms in the
    /// model's order, into positions (V x 3). frames: 12 doubles a particle, R_j column-major
    /// then x_j (m).
    void (*skin)(const SkinLayoutView&, const double* frames, double* positions) = nullptr;
    /// n vectors (n x 3) in place: each to v / sqrt((x x + y y) + z z), or (0, 1, 0) where that
    /// length is 0 or not finite (engine/mesh.hpp normalize_or_up's operations).
    void (*normalize)(int n, double* v) = nullptr;
    void (*turn)(const CentreTurnArgs&) = nullptr;
    /// nullptr where the step's scalar loops serve (scalar, sse2)
    void (*predict)(const ParticleMotionArgs&) = nullptr;
    void (*integrate)(const ParticleMotionArgs&) = nullptr;
};

/// The kernels of a path; solve == nullptr where this build did not compile it.
const GroupKernel& group_kernel(SimdPath path);

namespace kernels {
// Defined by engine/group_kernel_{scalar,sse2,avx2,avx512}.cpp (empty where not built).
extern const GroupKernel scalar_kernel;
extern const GroupKernel sse2_kernel;
extern const GroupKernel avx2_kernel;
extern const GroupKernel avx512_kernel;
}  // namespace kernels

}  // namespace oph
