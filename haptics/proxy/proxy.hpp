// The 3-DOF god-object / proxy (method.md section 3): a small sphere that follows the
// device end-point but never passes through a deforming triangle surface.
//
//   - Constraint-based proxy: Zilles & Salisbury 1994 (god-object, at most three active
//     constraint planes, minimise |l - u|) and Ruspini, Kolarov & Khatib 1997 (a sphere
//     swept against the surface, the sub-goal / force-shading scheme, friction cone).
//   - Force shading: Morgenbesser & Srinivasan 1996 (interpolated vertex normals).
//   - Deforming surface: the contacts are stored as (triangle, barycentric coordinates), so
//     the proxy rides the surface when it moves between ticks.
//
// A tick: the contacts are carried with the surface; then, up to max_iterations times,
// each contact is re-evaluated at the proxy (closest point on its triangle; dropped beyond
// r + 2 skin), touching triangles are added when needed, the goal is the exact minimiser of
// |x - target| over at most three planes at r + skin, and the sphere is swept towards it
// with radius r + skin/2 (half a skin inside the planes, so sliding on a plane never hits
// it again); a hit stops it there and adds that triangle. The sweep, not the planes, is
// what keeps the sphere out: the proxy is never below the surface by more than its skin.
// With one contact at an edge, the goal is exact instead of the tangent plane's (the nearest
// point of the faces' planes over their faces and of the edge's cylinder between them:
// Proxy::exact_edge_goal), reached by rolling round the edge in swept chords and then going
// straight, so crossing a crease takes one step, not a creep of several. Known cost: two or
// three contacts at edges or vertices at once still creep on their tangent planes (0.03 % of
// ticks reach max_iterations on the bunny's back, 1.0 % before the exact step).
//
// Units: metres. update() runs in the 1 kHz loop: it allocates nothing, takes no lock and
// logs nothing; everything is double precision.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/math.hpp"
#include "haptics/proxy/bvh.hpp"

namespace oph::haptics {

struct ProxySettings {
    double radius_m = 0.001;      ///< proxy sphere radius r_p (m)
    double skin_m = 1e-5;         ///< gap kept between sphere and surface (m): the centre rests
                                  ///< at radius_m + skin_m from the surface; 0 < skin_m < radius_m
    bool force_shading = false;   ///< interpolated vertex normals (Morgenbesser & Srinivasan 1996)
    double friction_static = 0.0; ///< mu_s: sticks while |tangential offset| <= mu_s * depth
    double friction_dynamic = 0.0;///< mu_d <= mu_s: while sliding, lags by mu_d * depth
    int release_after_ticks = 10; ///< a proxy held in contact while the device is free of a closed
                                  ///< surface (outside it, the sphere at the device touching
                                  ///< nothing) for this many ticks in a row is released to the
                                  ///< device, 1..1000 (10 ms at 1 kHz; see Proxy::escaped)
    int max_iterations = 4;       ///< constraint/sweep iterations per tick, 1..64: the bound on a
                                  ///< tick's cost (p99 7.7 us on the full bunny); motion left
                                  ///< over (rolling off a crease, a new third plane) finishes
                                  ///< in the next tick
};

/// "" when usable, else the first problem as "field = value: expected ...".
std::string proxy_settings_problem(const ProxySettings& s);

/// One active constraint: where the proxy touches the surface.
struct ProxyContact {
    int triangle = -1;
    TriFeature feature = TriFeature::Face;  ///< which part of the triangle is closest
    Vec3 barycentric = Vec3::Zero();        ///< contact point = sum b_i v_i
    Vec3 point = Vec3::Zero();              ///< contact point on the surface (m)
    Vec3 normal = Vec3::Zero();             ///< unit constraint normal: the face normal, (l - point)
                                            ///< normalised at an edge or vertex, or with force
                                            ///< shading the blended vertex normal
    double depth_m = 0.0;                   ///< Lagrange multiplier: how far the target lies
                                            ///< beyond this plane (m); >= 0
    Vec3 local_direction = Vec3::UnitZ();   ///< (l - point)/|l - point| in the triangle's frame
                                            ///< (v0->v1, n x (v0->v1), n), for riding
    bool tangent_plane = false;             ///< the plane is the sphere's tangent plane at an
                                            ///< edge or vertex (false: the face's own plane)
    int across = -1;                        ///< at an edge: the triangle on its other side, when
                                            ///< the last search found it touching (else -1)
};

class Proxy {
public:
    static constexpr int kMaxContacts = 3;

    explicit Proxy(const ProxySettings& settings = {});

    /// Puts the proxy at position_m with no contacts (it must be outside the surface).
    void reset(const Vec3& position_m);
    /// New settings (a live change of radius, shading, friction ...) keeping the position and
    /// the contacts: the next update() carries them at the new radius and drops any out of reach.
    void configure(const ProxySettings& settings) { settings_ = settings; }

    /// The surface is closed and consistently oriented (every edge shared by two triangles
    /// in opposite directions: closed_surface() in this header): it has an inside, and a
    /// proxy held against it while the device is outside is released (escaped(), below).
    void set_closed_surface(bool closed) { closed_surface_ = closed; }

    /// One haptic tick. positions/normals/triangles: the current surface (normals are read
    /// only with force shading and may then be per-vertex unit normals; otherwise they may be
    /// empty); bvh: built on these same triangles and refitted to these positions.
    /// (1) carry the contacts with the surface, (2) move towards the device position with
    /// at most three constraint planes, sweeping the sphere, (3) force shading, (4) friction.
    void update(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                const std::vector<std::array<int, 3>>& triangles, const Bvh& bvh,
                const Vec3& device_position_m);

    const Vec3& position() const { return position_; }
    /// This tick released a stranded proxy: for release_after_ticks ticks in a row it was held
    /// in contact with a closed surface while the device was outside that surface (winding
    /// number 0) with nothing within the proxy's reach. An unobstructed god-object reaches
    /// such a device within a few ticks, so a proxy still held is on the wrong side of the
    /// object: the surface folded or swept over it, or a reading jumped through the object,
    /// and its constraints would pull the user back into the object for as long as the run
    /// lasts. It is put at the device with no contacts instead (by definition the god-object
    /// is where the device is when the device is outside).
    bool escaped() const { return escaped_; }
    long escapes() const { return escapes_; }
    bool in_contact() const { return num_contacts_ > 0; }
    int num_constraints() const { return num_contacts_; }
    const ProxyContact& contact(int i) const { return contacts_[i]; }
    /// The contact with the largest depth (the one that carries most of the force); only
    /// valid while in_contact().
    const ProxyContact& primary_contact() const { return contacts_[primary_]; }
    bool sliding() const { return sliding_; }
    int last_iterations() const { return iterations_; }
    const ProxySettings& settings() const { return settings_; }

    /// Signed distance of the proxy centre from the surface minus radius_m (m): about +skin_m
    /// when resting on it, negative when the sphere reaches below the surface. Bounded cost:
    /// the closest-point query looks only within kPenetrationReach radii; beyond, the value
    /// is ±(kPenetrationReach - 1) radii, its sign from the winding number on a closed surface
    /// (+ on an open one).
    double penetration(const std::vector<Vec3>& positions, const Bvh& bvh) const;
    static constexpr double kPenetrationReach = 20.0;

private:
    struct Plane {
        Vec3 n;
        double c;  // n . x >= c
    };
    void carry(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles);
    bool evaluate(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                  ProxyContact& c) const;
    bool refresh(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles);
    void acquire(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                 const Bvh& bvh);
    void prune();
    /// Winding number of the surface about p (0 outside), from up to three ray directions
    /// until one passes clear of every edge and vertex.
    int winding(const std::vector<Vec3>& positions, const Bvh& bvh, const Vec3& p) const;
    void release_if_stranded(const std::vector<Vec3>& positions, const Bvh& bvh, const Vec3& device_m);
    // held: the target is friction's, keep planes the goal is within a skin of; drop = false:
    // only record the multipliers as depths, keeping every contact
    bool solve(const Vec3& target, bool record_depth, Vec3& goal, bool held = false, bool drop = true);
    /// One contact's exact step round its edge (Proxy::exact_edge_goal): roll from the edge
    /// point edge_from round to edge_to + (r + skin) towards, then go straight to goal.
    struct EdgeStep {
        Vec3 goal, edge_from, edge_to, towards;
    };
    bool exact_edge_goal(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                         const ProxyContact& c, const Vec3& target, EdgeStep& step) const;
    bool roll_round_edge(const std::vector<Vec3>& positions, const Bvh& bvh, double r_hit, const EdgeStep& step,
                         SweepHit& hit);
    void add_contact(const SweepHit& hit);
    void depenetrate(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                     const Bvh& bvh);
    void finish(const std::vector<Vec3>& positions, const std::vector<Vec3>& normals,
                const std::vector<std::array<int, 3>>& triangles);
    Vec3 shaded_normal(const ProxyContact& c, const std::vector<Vec3>& normals,
                       const std::vector<std::array<int, 3>>& triangles) const;

    ProxySettings settings_;
    Vec3 position_ = Vec3::Zero();
    std::array<ProxyContact, kMaxContacts + 1> contacts_{};  // one spare for a new hit
    int num_contacts_ = 0;
    int primary_ = 0;
    bool sliding_ = false;
    int iterations_ = 0;
    bool closed_surface_ = false;
    bool escaped_ = false;
    int stranded_ticks_ = 0;  ///< consecutive ticks held in contact with the device free
    long escapes_ = 0;
};

/// Whether a triangle mesh is closed and consistently oriented: every directed edge (a, b)
/// appears once and its reverse (b, a) once. Allocates (call when a model is built).
bool closed_surface(const std::vector<std::array<int, 3>>& triangles);

}  // namespace oph::haptics
