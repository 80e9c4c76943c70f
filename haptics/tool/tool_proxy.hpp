// The 6-DOF god-object of a rigid tool (issue 17; docs/tools.md): the tool's proxy pose
// follows the device's pose but stays outside the deforming surface, touching it at several
// points at once (faces, edges, vertices; several parts of the tool).
//
// Method: the constraint-based quasi-static god-object of Ortega, Redon & Coquillart (2007).
// Each iteration minimises the coupling's own energy
//     1/2 k_f |dx - dx*|^2 + 1/2 k_t |dθ - dθ*|^2,   (dx*, dθ*) = the way to the device's pose,
// over the proxy's displacement (dx, dθ), subject to one linearised non-penetration row per
// contact,  n_i · (dx + dθ × a_i) >= -g_i  (g_i the contact's gap beyond the skin, a_i its
// lever arm from the grip). The metric is the coupling's stiffness (Ortega et al. use the
// tool's mass matrix): at the solution the contact forces λ_i n_i (N) are exactly the wrench
// the coupling renders, so the user's torque is r × F of the contacts and the object can be
// given each contact's share. The small QP (6 unknowns, up to kMaxToolRows rows) is
// solved exactly by the dual active-set method of Goldfarb & Idnani (1983), so symmetric
// contacts give a torque of round-off. Instead of continuous collision detection for rotations, motion is
// bounded (conservative advancement): the tick gathers every triangle within a reach of each
// part (first_reach_m; farther, in at most two widenings, once a step needs it; or the last
// tick's pairs on an unchanged surface while their budget lasts), and no point of the tool
// moves farther than that reach, so no triangle that was not gathered can be crossed.
// Cost is bounded: kMaxToolParts parts, kMaxToolContacts pairs (kMaxToolRows rows), two
// widenings, max_iterations iterations, solver_steps active-set steps.
//
// update() runs in the 1 kHz loop: it allocates nothing, takes no lock and logs nothing.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/math.hpp"
#include "haptics/proxy/bvh.hpp"
#include "haptics/tool/segment_triangle.hpp"
#include "haptics/tool/tool.hpp"

namespace oph::haptics {

/// The most contacts ((part, triangle) pairs) a tool keeps in a tick: the nearest ones; the
/// tick's motion is bounded by the nearest one left out.
inline constexpr int kMaxToolContacts = 48;
/// Each contact is one row for a sphere; for a capsule two or three (ToolProxy::evaluate): a
/// line contact's two ends of the interval where the distance ties, or the closest point, the
/// axis end farther from it and, where the closest point lies inside the axis, the nearer end.
inline constexpr int kRowsPerPair = 3;
inline constexpr int kMaxToolRows = kRowsPerPair * kMaxToolContacts;

struct ToolProxySettings {
    double skin_m = 1e-5;          ///< gap kept between the tool and the surface (m), > 0
    double reach_m = 0.002;        ///< the farthest any tool point moves in one tick (m): the
                                   ///< contact search's margin (2 m/s at 1 kHz)
    double first_reach_m = 2.5e-4; ///< the tick's first search (m), in (skin_m, reach_m]: the
                                   ///< rest of reach_m is searched only once a step needs it
                                   ///< (0.25 m/s at 1 kHz; reach_m: always the full search)
    double k_f_N_per_m = 300.0;    ///< the metric's translational weight: the coupling's k_f
    double k_t_Nm_per_rad = 0.1;   ///< ... and rotational: the coupling's k_t
    int max_iterations = 8;        ///< gather-once, solve-and-move iterations per tick, 1..64 (a
                                   ///< tick stops after a move under 1e-4 skin_m: two or three
                                   ///< sliding on the bunny; the tool in a pit the deforming box
                                   ///< closes around can take more)
    int solver_steps = 200;        ///< active-set steps per solve, 1..1000 (a solve takes about
                                   ///< twice its active rows; the bound is never reached in tests)
    /// The steps of a tick, 1..64, whose rows are found afresh before the rows that pushed are
    /// held at their planes. 4 lets a tool roll over a convex facet edge within the tick: on a
    /// 24-facet sphere a pad of spheres ends 2.9 um, a capsule 3.7 um from where a second tick
    /// would take it, against 22 and 24 um with 1 (held from the second step), at one or two
    /// more steps in 1-2 % of the bench's ticks (docs/tools.md, "Sliding over facet edges").
    /// At max_iterations or more no row is ever held: every step finds them afresh (the rule
    /// docs/tools.md tried and dropped).
    int fresh_steps = 4;
    /// A stranded tool is released after this many ticks in a row (1..100000; the session sets
    /// kStrandedRelease_s at its rate): see ToolProxy::escaped().
    int release_after_ticks = 10;
};

/// "" when usable, else "field = value: expected ...".
std::string tool_proxy_settings_problem(const ToolProxySettings& s);

/// One contact row of the tool with the surface (a pair has up to kRowsPerPair: ToolProxy::merged).
struct ToolContact {
    int part = 0;                  ///< which part of the tool
    int triangle = -1;
    TriFeature feature = TriFeature::Face;
    Vec3 barycentric = Vec3::Zero();  ///< of point_m on the triangle
    Vec3 point_m = Vec3::Zero();   ///< on the surface
    Vec3 normal = Vec3::Zero();    ///< unit, from the surface towards the tool
    Vec3 axis_point_m = Vec3::Zero();  ///< the part's closest point on its axis (world)
    double gap_m = 0.0;            ///< distance minus radius minus skin (m): < 0 is too close
    double force_N = 0.0;          ///< λ: the push along normal the contact carries (>= 0)
    /// The push the object is given here (N, >= 0): the minimum-norm spread of the same wrench
    /// over every touching contact (ToolProxy::spread_shares); sums to Σ force_N.
    double share = 0.0;
};

class ToolProxy {
public:
    ToolProxy(const ToolDesc& tool, const ToolProxySettings& settings);

    /// The proxy at this pose, with no contacts.
    void reset(const Vec3& position_m, const Quat& orientation);
    /// New settings (a live k_f, k_t), keeping the pose (the next tick searches afresh).
    void configure(const ToolProxySettings& settings) {
        settings_ = settings;
        searched_version_ = -1;
    }

    /// One haptic tick against the current surface (bvh built on `triangles`, refitted to
    /// `positions`), towards the device's pose. `surface_version` names the state of the
    /// surface that `positions` holds (SurfaceSnapshot::version: it changes whenever the
    /// surface does), or is -1 where unknown. While it names the surface the last search
    /// was made on, a tick starts from that search's pairs instead of searching again, as
    /// long as what is left of its motion budget is at least half of first_reach_m: a pair
    /// it left out was farther than that budget then, and neither the surface nor, beyond
    /// the budget, the tool has moved since (docs/tools.md, "A search kept while the surface
    /// stands"). A wrong version (the surface changed, the version did not) lets the tool
    /// through a surface: pass -1 when unsure.
    void update(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles, const Bvh& bvh,
                const Vec3& device_m, const Quat& device_orientation, long surface_version = -1);

    const Vec3& position() const { return position_; }
    const Quat& orientation() const { return orientation_; }
    const ToolDesc& tool() const { return tool_; }
    const ToolProxySettings& settings() const { return settings_; }
    /// The rows: pair i's are 3i, 3i + 1 and 3i + 2 (kRowsPerPair). For a capsule 3i + 1 is a
    /// live row (a line contact's other end, or the axis end farther from the closest point)
    /// and 3i + 2 the nearer end where the closest point lies inside the axis; a row a pair
    /// does not use has force and share 0 (a sphere's 3i + 1 and 3i + 2).
    int num_contacts() const { return kRowsPerPair * num_pairs_; }
    const ToolContact& contact(int i) const { return contacts_[static_cast<std::size_t>(i)]; }
    /// (Part, triangle) pairs kept this tick, at most kMaxToolContacts.
    int num_pairs() const { return num_pairs_; }
    /// Pair i's rows as one contact: force and share summed, the points (and barycentric)
    /// share-weighted, so r × (share n) about any point is the rows' together.
    ToolContact merged(int i) const;
    /// Some contact carries a push (λ > 0).
    bool in_contact() const { return in_contact_; }
    /// The surface is closed and consistently oriented, so it has an inside: only then can a
    /// stranded tool (escaped(), below) be told from a pressing one. Off by default.
    void set_closed_surface(bool closed) { closed_surface_ = closed; }
    /// This tick released a stranded tool: for release_after_ticks ticks in a row the proxy was
    /// away from the device's pose (farther than a skin, or turned by more than a skin at the
    /// tool's extent) while the tool at that pose was clear of a closed surface and outside it
    /// (tool_clear_of_surface, margin two skins). An unobstructed god-object reaches such a pose
    /// within a few ticks, so a tool still away is on the wrong side of the object (a reading
    /// jumped through it; its surface swept over the tool; the tool sank into it where a soft
    /// coupling let the surface through) and its coupling would pull the user back into the
    /// object. It is put at the device's pose with no contacts instead. (A free tool lagging a
    /// hand faster than reach_m per tick is put there too: its lag was a drag in free air.)
    bool escaped() const { return escaped_; }
    long escapes() const { return escapes_; }
    /// The contact with the largest share of the push (valid while in_contact()): where the
    /// object is pushed hardest.
    int primary_contact() const { return primary_; }
    int last_iterations() const { return iterations_; }
    /// The smallest distance of a contact's surface point to its part's axis minus the part's
    /// radius (m): about +skin resting, negative when the tool reaches below the surface;
    /// reach_m + skin when no pair was gathered (nothing within the search's reach: first_reach_m
    /// unless it widened, or what is left of a kept search's budget, so a tool 0.25 to 2 mm from
    /// the surface reads that too).
    double penetration_m() const { return penetration_m_; }
    /// Ticks whose contact search overflowed its buffers (the proxy was held still: no motion
    /// can be proved safe). Counted, never expected on the shipped scenes.
    long held_ticks() const { return held_ticks_; }
    /// Ticks that searched farther than they first did (a step the first search's budget held
    /// back: first_reach_m, or what was left of a kept search's).
    long widened_ticks() const { return widened_ticks_; }
    /// Ticks that started from the last tick's search (the surface's version unchanged).
    long kept_searches() const { return kept_searches_; }
    /// Solves that found no pose clearing every contact (the tool jammed between surfaces
    /// closing on it): it was solved again with the penetrations held (no gap below zero
    /// asked back), so it slides but goes no deeper; if even that fails it holds still. Counted.
    long solver_failures() const { return solver_failures_; }

private:
    using Vec6 = Eigen::Matrix<double, 6, 1>;
    void gather(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles, const Bvh& bvh,
                double reach_m);
    void restart_rows();
    void evaluate(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles);
    void evaluate_row(int i, const ToolPart& part, const SegmentTriangleClosest& cl, const Vec3& v0, const Vec3& v1,
                      const Vec3& v2);
    Vec6 solve(const Vec6& target);
    void unused_row(int i);
    void mark_implied();
    void hold_pushing_rows(int step);
    void spread_shares();
    void release_if_stranded(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                             const Bvh& bvh, const Vec3& device_m, const Quat& device_q);
    struct FacePlane {
        Vec3 normal = Vec3::UnitY();
        double offset_m = 0.0;  ///< normal · x on the triangle's plane
    };
    std::array<FacePlane, kMaxToolRows> face_{};  ///< each row's triangle's plane
    std::array<bool, kMaxToolRows> implied_{};    ///< a coplanar face row implies this row, or it is
                                                  ///< a row its pair does not use
    std::array<bool, kMaxToolRows> behind_{};     ///< the far side of a thin part: no row
    bool touching(int i) const;

    ToolDesc tool_;
    ToolProxySettings settings_;
    double extent_m_ = 0.0;
    Vec3 position_ = Vec3::Zero();
    Quat orientation_ = Quat::Identity();
    std::array<ToolContact, kMaxToolRows> contacts_{};
    std::array<bool, kMaxToolRows> unused_{};     ///< a row its pair does not use this step
    std::array<bool, kMaxToolRows> held_{};       ///< a row that pushed after the tick's fresh steps keeps its point and plane
    std::array<Vec3, kMaxToolRows> held_point_{}; ///< ... its tool point, in the tool's frame (m)
    std::array<double, kMaxToolRows> held_offset_{};  ///< ... its plane: normal · x = offset (m)
    int num_pairs_ = 0;
    double budget_m_ = 0.0;         ///< how far tool points may still move on the last search's pairs
                                    ///< (carried to the next tick while its search is kept)
    bool limited_ = false;          ///< the last gather's budget is less than its reach (pairs left
                                    ///< out, or an overflow): a wider one would not raise it
    std::array<Vec6, kMaxToolRows> rows_{};  ///< J_i = [n_i; a_i × n_i]
    std::array<double, kMaxToolRows> lambda_{};
    bool in_contact_ = false;
    int primary_ = 0;
    int iterations_ = 0;
    double penetration_m_ = 0.0;
    long held_ticks_ = 0;
    long searched_version_ = -1;  ///< the surface version the pairs were gathered on (-1: none)
    long kept_searches_ = 0;
    long widened_ticks_ = 0;
    bool solver_failed_ = false;   ///< the last solve found no pose holding every row
    long solver_failures_ = 0;
    bool closed_surface_ = false;
    bool escaped_ = false;
    int stranded_ticks_ = 0;       ///< consecutive ticks away from a device pose proved clear
    long escapes_ = 0;
    static constexpr int kCandidates = 512;  ///< triangle ids a tick's search may hold
    std::array<int, kCandidates> candidate_{};
};

}  // namespace oph::haptics
