// Triangle-mesh utilities: validation, welding, normals, bounds, volume and OBJ output.
// Loading through assimp lives in mesh_io.cpp.
#include "engine/mesh.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <system_error>
#include <utility>

namespace oph {
namespace {

bool is_finite(const Vec3& p) {
    return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

// A triangle counts as having area when |(b - a) x (c - a)| (twice its area) exceeds this
// fraction of the squared bounding-box diagonal: relative, so it does not depend on units,
// and far below any triangle a real model has, yet above the rounding noise of an exactly
// collinear triple.
constexpr double kRelativeAreaEpsilon = 1e-14;

// Shortest decimal text that reads back as exactly `v`.
void append_number(std::string& out, double v) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    if (res.ec == std::errc()) {
        out.append(buf, res.ptr);
    } else {  // cannot happen for 64 bytes, but never write garbage
        const int n = std::snprintf(buf, sizeof buf, "%.17g", v);
        out.append(buf, static_cast<std::size_t>(std::max(n, 0)));
    }
}

std::string format_vec(const Vec3& p) {
    std::string s = "(";
    for (int i = 0; i < 3; ++i) {
        if (i > 0) s += ", ";
        append_number(s, p[i]);
    }
    s += ")";
    return s;
}

void check_indices(const TriMesh& mesh, const char* what) {
    const auto n = static_cast<long long>(mesh.positions.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        for (int k : mesh.triangles[t]) {
            if (k < 0 || k >= n) {
                throw MeshError(std::string(what) + ": triangle " + std::to_string(t) +
                                " references vertex " + std::to_string(k) + ", but the mesh has " +
                                std::to_string(n) + " vertices");
            }
        }
    }
}

}  // namespace

std::string mesh_problem(const TriMesh& mesh) {
    if (mesh.positions.empty()) return "mesh has no vertices";
    if (mesh.triangles.empty()) return "mesh has no triangles";
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        if (!is_finite(mesh.positions[i])) {
            return "vertex " + std::to_string(i) + " has a non-finite coordinate " +
                   format_vec(mesh.positions[i]);
        }
    }
    if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()) {
        return "mesh has " + std::to_string(mesh.normals.size()) + " normals for " +
               std::to_string(mesh.positions.size()) + " vertices";
    }
    const auto n = static_cast<long long>(mesh.positions.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const auto& tri = mesh.triangles[t];
        for (int k : tri) {
            if (k < 0 || k >= n) {
                return "triangle " + std::to_string(t) + " references vertex " + std::to_string(k) +
                       ", out of range [0, " + std::to_string(n) + ")";
            }
        }
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
            return "triangle " + std::to_string(t) + " repeats a vertex (" + std::to_string(tri[0]) +
                   ", " + std::to_string(tri[1]) + ", " + std::to_string(tri[2]) + ")";
        }
    }
    const double diag = bounds(mesh.positions).diagonal();
    if (!(diag > 0.0)) return "degenerate: zero bounding-box extent (all vertices coincide)";
    const double min_cross = kRelativeAreaEpsilon * diag * diag;
    const bool any_area = std::any_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const auto& tri) {
        const Vec3& a = mesh.positions[static_cast<std::size_t>(tri[0])];
        const Vec3& b = mesh.positions[static_cast<std::size_t>(tri[1])];
        const Vec3& c = mesh.positions[static_cast<std::size_t>(tri[2])];
        return (b - a).cross(c - a).norm() > min_cross;
    });
    if (!any_area) {
        return "degenerate: no triangle has non-zero area (all " + std::to_string(mesh.triangles.size()) +
               " triangles are zero-area)";
    }
    return "";
}

int weld_vertices(TriMesh& mesh, double rel_tolerance) {
    const std::size_t n = mesh.positions.size();
    if (n == 0) return 0;
    const Aabb box = bounds(mesh.positions);
    const double diag = std::isfinite(box.diagonal()) ? box.diagonal() : 0.0;
    const double tol = (std::isfinite(rel_tolerance) && rel_tolerance > 0.0) ? rel_tolerance * diag : 0.0;
    const double tol2 = tol * tol;
    // Grid cells of side >= tol, so a partner within tol lies in one of the 27 cells around a
    // vertex. The floor of 1e-12 diagonals keeps cell coordinates inside int64 (and gives
    // tol == 0, exact duplicates only, a grid too); with diag == 0 everything is one cell.
    double cell = std::max(tol, 1e-12 * diag);
    if (!(cell > 0.0)) cell = 1.0;

    using Key = std::array<std::int64_t, 3>;
    auto key_of = [&](const Vec3& p) {
        Key k{};
        for (int i = 0; i < 3; ++i) k[static_cast<std::size_t>(i)] =
            static_cast<std::int64_t>(std::floor((p[i] - box.lo[i]) / cell));
        return k;
    };

    // (cell key, vertex index), sorted: every cell is a contiguous, index-ordered run.
    std::vector<std::pair<Key, int>> grid;
    grid.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (is_finite(mesh.positions[i])) grid.emplace_back(key_of(mesh.positions[i]), static_cast<int>(i));
    }
    std::sort(grid.begin(), grid.end());

    // Vertices are visited in index order; each maps to the lowest-index representative
    // within tol, or becomes a representative itself. Independent of hashing, so deterministic.
    std::vector<int> rep(n, -1);
    std::vector<int> new_index(n, -1);
    std::vector<Vec3> kept;
    kept.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& p = mesh.positions[i];
        int best = -1;
        if (is_finite(p)) {
            const Key k = key_of(p);
            for (std::int64_t dx = -1; dx <= 1; ++dx) {
                for (std::int64_t dy = -1; dy <= 1; ++dy) {
                    for (std::int64_t dz = -1; dz <= 1; ++dz) {
                        const Key q{k[0] + dx, k[1] + dy, k[2] + dz};
                        auto it = std::lower_bound(grid.begin(), grid.end(), std::make_pair(q, -1));
                        for (; it != grid.end() && it->first == q; ++it) {
                            const int j = it->second;
                            if (static_cast<std::size_t>(j) >= i) break;  // only earlier vertices
                            if (best >= 0 && j >= best) break;
                            if (rep[static_cast<std::size_t>(j)] != j) continue;
                            if ((mesh.positions[static_cast<std::size_t>(j)] - p).squaredNorm() <= tol2) {
                                best = j;
                                break;
                            }
                        }
                    }
                }
            }
        }
        if (best < 0) {
            rep[i] = static_cast<int>(i);
            new_index[i] = static_cast<int>(kept.size());
            kept.push_back(p);
        } else {
            rep[i] = best;
            new_index[i] = new_index[static_cast<std::size_t>(best)];
        }
    }

    int dropped = 0;
    std::size_t out = 0;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        std::array<int, 3> tri = mesh.triangles[t];
        bool valid = true;
        for (int& k : tri) {
            if (k < 0 || static_cast<std::size_t>(k) >= n) {
                valid = false;  // leave out-of-range indices for mesh_problem to report
                break;
            }
            k = new_index[static_cast<std::size_t>(k)];
        }
        if (!valid) tri = mesh.triangles[t];
        if (valid && (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2])) {
            ++dropped;
            continue;
        }
        mesh.triangles[out++] = tri;
    }
    mesh.triangles.resize(out);
    const bool had_normals = !mesh.normals.empty();
    mesh.positions = std::move(kept);
    mesh.normals.clear();
    if (had_normals) compute_vertex_normals(mesh);
    return dropped;
}

void compute_vertex_normals(TriMesh& mesh) {
    compute_vertex_normals(mesh.positions, mesh.triangles, mesh.normals);
}

void compute_vertex_normals(const std::vector<Vec3>& positions,
                            const std::vector<std::array<int, 3>>& triangles,
                            std::vector<Vec3>& normals) {
    sum_face_normals(positions, triangles, normals);
    normalize_or_up(normals);
}

void sum_face_normals(const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
                      std::vector<Vec3>& normals) {
    const std::size_t n = positions.size();
    if (normals.size() != n) normals.resize(n);
    for (Vec3& v : normals) v.setZero();
    for (const auto& tri : triangles) {
        const auto a = static_cast<std::size_t>(tri[0]);
        const auto b = static_cast<std::size_t>(tri[1]);
        const auto c = static_cast<std::size_t>(tri[2]);
        if (a >= n || b >= n || c >= n) continue;  // negative indices wrap to huge values
        // The cross product's length is twice the area: area weighting for free.
        const Vec3 w = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        normals[a] += w;
        normals[b] += w;
        normals[c] += w;
    }
}

void normalize_or_up(std::vector<Vec3>& normals) {
    for (Vec3& v : normals) {  // written out: the SIMD paths' lanes do these operations
        const double len = std::sqrt((v.x() * v.x() + v.y() * v.y()) + v.z() * v.z());
        if (len > 0.0 && std::isfinite(len)) {
            v = Vec3(v.x() / len, v.y() / len, v.z() / len);
        } else {
            v = Vec3(0.0, 1.0, 0.0);
        }
    }
}

Aabb bounds(const std::vector<Vec3>& points) {
    Aabb box;
    for (const Vec3& p : points) {
        if (!is_finite(p)) continue;  // mesh_problem reports these; keep the box meaningful
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
    }
    return box;
}

void transform_mesh(TriMesh& mesh, double scale, const Vec3& translation) {
    for (Vec3& p : mesh.positions) p = scale * p + translation;
    if (scale < 0.0) {
        // x -> -x turns the surface inside out: restore counter-clockwise-from-outside winding
        // and the outward normals.
        for (auto& tri : mesh.triangles) std::swap(tri[1], tri[2]);
        for (Vec3& v : mesh.normals) v = -v;
    }
}

double enclosed_volume(const TriMesh& mesh) {
    check_indices(mesh, "enclosed_volume");
    if (mesh.triangles.empty()) return 0.0;
    // Measured about the box centre rather than the origin: the same value for a closed
    // surface, with less cancellation for a model far from the origin.
    const Vec3 o = bounds(mesh.positions).center();
    const Vec3 origin = is_finite(o) ? o : Vec3::Zero();
    double six_v = 0.0;
    for (const auto& tri : mesh.triangles) {
        const Vec3 a = mesh.positions[static_cast<std::size_t>(tri[0])] - origin;
        const Vec3 b = mesh.positions[static_cast<std::size_t>(tri[1])] - origin;
        const Vec3 c = mesh.positions[static_cast<std::size_t>(tri[2])] - origin;
        six_v += a.dot(b.cross(c));
    }
    return six_v / 6.0;
}

void save_obj(const TriMesh& mesh, const std::string& path, const std::string& header_comment) {
    check_indices(mesh, path.c_str());

    std::string text;
    text.reserve(64 + header_comment.size() + mesh.positions.size() * 40 + mesh.triangles.size() * 24);
    if (!header_comment.empty()) {
        std::istringstream lines(header_comment);
        std::string line;
        while (std::getline(lines, line)) {
            if (!line.empty() && line.back() == '\r') line.pop_back();
            text += line.empty() ? "#" : "# " + line;
            text += '\n';
        }
    }
    text += "# " + std::to_string(mesh.positions.size()) + (mesh.positions.size() == 1 ? " vertex, " : " vertices, ") +
            std::to_string(mesh.triangles.size()) + (mesh.triangles.size() == 1 ? " triangle\n" : " triangles\n");
    for (const Vec3& p : mesh.positions) {
        text += "v ";
        append_number(text, p.x());
        text += ' ';
        append_number(text, p.y());
        text += ' ';
        append_number(text, p.z());
        text += '\n';
    }
    for (const auto& tri : mesh.triangles) {
        text += "f " + std::to_string(tri[0] + 1) + ' ' + std::to_string(tri[1] + 1) + ' ' +
                std::to_string(tri[2] + 1) + '\n';
    }

    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) {
        throw MeshError(path + ": cannot open for writing: " + std::strerror(errno));
    }
    const std::size_t written = std::fwrite(text.data(), 1, text.size(), f);
    const int write_errno = errno;
    const bool closed = std::fclose(f) == 0;
    if (written != text.size() || !closed) {
        throw MeshError(path + ": cannot write the file: " +
                        std::strerror(written != text.size() ? write_errno : errno));
    }
}

}  // namespace oph
