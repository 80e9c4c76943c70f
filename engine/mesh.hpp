// Triangle surface meshes: the rendered, skinned surface of a soft object.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/math.hpp"

namespace oph {

struct TriMesh {
    std::vector<Vec3> positions;              ///< vertex positions (m)
    std::vector<std::array<int, 3>> triangles;///< counter-clockwise seen from outside
    std::vector<Vec3> normals;                ///< unit per-vertex normals (area-weighted)
};

struct Aabb {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
    Vec3 size() const { return hi - lo; }
    Vec3 center() const { return 0.5 * (lo + hi); }
    double diagonal() const { return (hi - lo).norm(); }
};

/// A mesh that cannot be used. what() names the file (when there is one) and the problem,
/// e.g. "assets/meshes/x.obj: vertex 12 has a non-finite coordinate (nan, 0, 1)".
class MeshError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct MeshLoadOptions {
    /// Vertices closer than weld_tolerance * (bounding-box diagonal) are merged.
    /// Relative, so a 2 mm model and a 1 m model weld alike.
    double weld_tolerance = 1e-7;
};

/// What load_mesh did to a file's geometry (for tools, logs and tests).
struct MeshLoadStats {
    int source_meshes = 0;        ///< assimp meshes merged (counting node instances)
    int raw_vertices = 0;         ///< vertices as the importer delivered them (STL: 3 per face)
    int raw_triangles = 0;
    int welded_vertices = 0;      ///< after weld_vertices and dropping unreferenced vertices
    int collapsed_triangles = 0;  ///< triangles dropped because welding collapsed them
    int unreferenced_vertices = 0;///< vertices dropped because no triangle used them
};

/// Loads OBJ, PLY, STL, glTF/GLB (anything assimp reads) into one welded triangle mesh
/// with area-weighted normals. Every sub-mesh of the file is merged. Throws MeshError for a
/// missing, empty, unreadable, non-triangle, NaN-carrying or degenerate mesh.
TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});

/// Same as load_mesh, also reporting the raw and welded counts in `stats`.
TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options, MeshLoadStats& stats);

/// The same for a mesh file's bytes held in memory. `format` is the file's extension as
/// assimp knows it ("obj", "ply", "off", "stl", ...; letters and digits, required: the bytes
/// are handed to that format's importer only), `name` names the mesh in messages. Files the
/// bytes refer to (an OBJ's mtllib) are looked for as paths from the working directory.
/// Throws MeshError as load_mesh does, naming `name`.
TriMesh load_mesh_from_memory(std::span<const std::uint8_t> bytes, const std::string& format,
                              const std::string& name, const MeshLoadOptions& options = {});

/// Same as load_mesh_from_memory, also reporting the raw and welded counts in `stats`.
TriMesh load_mesh_from_memory(std::span<const std::uint8_t> bytes, const std::string& format,
                              const std::string& name, const MeshLoadOptions& options, MeshLoadStats& stats);

/// Writes a Wavefront OBJ (positions and triangles; normals are recomputed on load).
/// Throws MeshError when the file cannot be written.
void save_obj(const TriMesh& mesh, const std::string& path, const std::string& header_comment = "");

/// Checks a mesh built in memory: finite coordinates, triangle indices in range and not
/// repeated, at least one triangle of non-zero area, non-zero extent.
/// Returns "" when valid, otherwise the problem (without a file name).
std::string mesh_problem(const TriMesh& mesh);

/// Merges vertices closer than rel_tolerance * bbox diagonal, re-indexes triangles and drops
/// triangles that collapse (two equal indices). Returns the number of dropped triangles.
int weld_vertices(TriMesh& mesh, double rel_tolerance);

/// Recomputes unit area-weighted vertex normals (a vertex with only zero-area triangles gets (0,1,0); never NaN).
void compute_vertex_normals(TriMesh& mesh);

/// Same as compute_vertex_normals but into caller-owned storage: no allocation when
/// `normals` already has positions.size() entries (used by blending every step).
void compute_vertex_normals(const std::vector<Vec3>& positions,
                            const std::vector<std::array<int, 3>>& triangles,
                            std::vector<Vec3>& normals);

/// The two halves of compute_vertex_normals, for callers that normalise on their own (the
/// blend's SIMD paths): each vertex's sum of its triangles' (b - a) x (c - a), in triangle
/// order; then each sum n scaled to n / sqrt((x x + y y) + z z), or (0,1,0) where that
/// length is 0 or not finite.
void sum_face_normals(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                      std::vector<Vec3>& normals);
void normalize_or_up(std::vector<Vec3>& normals);

Aabb bounds(const std::vector<Vec3>& points);

/// Scales about the origin, then translates: x <- s * x + t.
void transform_mesh(TriMesh& mesh, double scale, const Vec3& translation);

/// Signed volume enclosed (m^3), positive for outward-facing counter-clockwise triangles.
double enclosed_volume(const TriMesh& mesh);

}  // namespace oph
