// oph-simplify-mesh: reduces a triangle mesh to a given vertex count with meshoptimizer.
//
//   oph-simplify-mesh IN OUT --vertices N
//
// IN is read through oph::load_mesh (any format assimp reads, welded); OUT is written as OBJ.
// meshopt_simplify takes a target *index* count, so the tool searches that target for the
// result whose referenced vertex count is closest to N (exactly N when any target gives it),
// then drops the vertices no triangle uses, keeping the survivors in their input order.
// Positions are the input's own as loaded (edge collapses keep one end point), so no
// coordinate is invented.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <meshoptimizer.h>

#include "engine/mesh.hpp"

namespace {

struct Result {
    std::vector<unsigned> indices;
    std::size_t vertices = 0;  // distinct vertices the indices reference
    float error = 0.0f;        // meshoptimizer's relative error
    std::size_t target = 0;
};

class Simplifier {
public:
    explicit Simplifier(const oph::TriMesh& mesh) : vertex_count_(mesh.positions.size()) {
        positions_.reserve(3 * mesh.positions.size());
        for (const oph::Vec3& p : mesh.positions)
            for (int i = 0; i < 3; ++i) positions_.push_back(static_cast<float>(p[i]));
        indices_.reserve(3 * mesh.triangles.size());
        for (const auto& t : mesh.triangles)
            for (int k : t) indices_.push_back(static_cast<unsigned>(k));
    }

    std::size_t index_count() const { return indices_.size(); }

    /// Multiplies meshoptimizer's relative error into the input's units.
    double scale() const {
        return static_cast<double>(meshopt_simplifyScale(positions_.data(), vertex_count_, 3 * sizeof(float)));
    }

    // Memoised: the searches below revisit targets.
    const Result& run(std::size_t target_index_count) {
        auto found = cache_.find(target_index_count);
        if (found != cache_.end()) return found->second;
        Result r;
        r.target = target_index_count;
        r.indices.resize(indices_.size());
        // target_error 1 (the whole model's extent) never stops the collapse early: the
        // index count alone decides.
        const std::size_t count = meshopt_simplify(r.indices.data(), indices_.data(), indices_.size(),
                                                   positions_.data(), vertex_count_, 3 * sizeof(float),
                                                   target_index_count, 1.0f, 0, &r.error);
        r.indices.resize(count);
        std::vector<char> used(vertex_count_, 0);
        for (unsigned k : r.indices) {
            if (!used[k]) {
                used[k] = 1;
                ++r.vertices;
            }
        }
        return cache_.emplace(target_index_count, std::move(r)).first->second;
    }

private:
    std::size_t vertex_count_;
    std::vector<float> positions_;
    std::vector<unsigned> indices_;
    std::map<std::size_t, Result> cache_;
};

// Best result for `want` vertices: exact if possible, otherwise the closest (then the one
// with the smaller error).
Result search(Simplifier& s, std::size_t want) {
    const std::size_t full = s.index_count();
    // The vertex count grows (almost) monotonically with the target: bisect for the smallest
    // target (in whole triangles) reaching `want` vertices.
    std::size_t lo = 0, hi = full / 3;
    while (lo < hi) {
        const std::size_t mid = (lo + hi) / 2;
        if (s.run(3 * mid).vertices >= want) hi = mid;
        else lo = mid + 1;
    }
    // Not strictly monotone, so look around the boundary too.
    const Result* best = nullptr;
    auto better = [&](const Result& r) {
        if (best == nullptr) return true;
        const auto d = [&](const Result& x) {
            return x.vertices > want ? x.vertices - want : want - x.vertices;
        };
        if (d(r) != d(*best)) return d(r) < d(*best);
        return r.error < best->error;
    };
    const std::size_t window = 64;
    const std::size_t from = lo > window ? lo - window : 0;
    const std::size_t to = std::min(full / 3, lo + window);
    for (std::size_t t = from; t <= to; ++t) {
        const Result& r = s.run(3 * t);
        if (better(r)) best = &r;
    }
    return *best;
}

struct Topology {
    std::size_t boundary_edges = 0;     // used by one triangle
    std::size_t nonmanifold_edges = 0;  // used by more than two
};

Topology topology(const oph::TriMesh& m) {
    std::map<std::pair<int, int>, int> edges;
    for (const auto& t : m.triangles) {
        for (int e = 0; e < 3; ++e) {
            const int a = t[static_cast<std::size_t>(e)];
            const int b = t[static_cast<std::size_t>((e + 1) % 3)];
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    }
    Topology top;
    for (const auto& [edge, count] : edges) {
        if (count == 1) ++top.boundary_edges;
        if (count > 2) ++top.nonmanifold_edges;
    }
    return top;
}

std::string fmt(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> files;
    long want_arg = -1;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--vertices" && i + 1 < argc) {
            char* end = nullptr;
            want_arg = std::strtol(argv[++i], &end, 10);
            if (end == argv[i] || *end != '\0' || want_arg < 3) {
                std::fprintf(stderr, "%s: --vertices needs an integer >= 3, got '%s'\n", argv[0], argv[i]);
                return 2;
            }
        } else if (!arg.empty() && arg[0] != '-') {
            files.push_back(arg);
        } else {
            std::fprintf(stderr, "%s: unexpected argument '%s'\n", argv[0], arg.c_str());
            files.clear();
            break;
        }
    }
    if (files.size() != 2 || want_arg < 0) {
        std::fprintf(stderr, "usage: %s IN OUT --vertices N\n", argv[0]);
        return 2;
    }
    const std::string& in = files[0];
    const std::string& out = files[1];
    const auto want = static_cast<std::size_t>(want_arg);

    try {
        oph::MeshLoadStats stats;
        const oph::TriMesh source = oph::load_mesh(in, {}, stats);
        if (want > source.positions.size()) {
            throw oph::MeshError(in + ": has " + std::to_string(source.positions.size()) +
                                 " vertices, fewer than the " + std::to_string(want) + " asked for");
        }
        Simplifier simplifier(source);
        const Result best = search(simplifier, want);

        // Compact: keep referenced vertices, in their original order.
        oph::TriMesh result;
        std::vector<int> remap(source.positions.size(), -1);
        for (unsigned k : best.indices) remap[k] = 0;
        for (std::size_t i = 0; i < remap.size(); ++i) {
            if (remap[i] == 0) {
                remap[i] = static_cast<int>(result.positions.size());
                result.positions.push_back(source.positions[i]);
            }
        }
        for (std::size_t t = 0; t + 2 < best.indices.size(); t += 3) {
            result.triangles.push_back({remap[best.indices[t]], remap[best.indices[t + 1]],
                                        remap[best.indices[t + 2]]});
        }
        oph::compute_vertex_normals(result);
        const std::string problem = oph::mesh_problem(result);
        if (!problem.empty()) throw oph::MeshError("simplified mesh: " + problem);

        const oph::Aabb box = oph::bounds(result.positions);
        const double diag = box.diagonal();
        std::size_t zero_area = 0;
        for (const auto& t : result.triangles) {
            const oph::Vec3& a = result.positions[static_cast<std::size_t>(t[0])];
            const oph::Vec3& b = result.positions[static_cast<std::size_t>(t[1])];
            const oph::Vec3& c = result.positions[static_cast<std::size_t>(t[2])];
            if ((b - a).cross(c - a).norm() <= 1e-14 * diag * diag) ++zero_area;
        }
        const Topology top = topology(result);
        const double v0 = oph::enclosed_volume(source);
        const double v1 = oph::enclosed_volume(result);
        const double abs_error = static_cast<double>(best.error) * simplifier.scale();

        const std::string header =
            "Simplified from " + in + " (" + std::to_string(source.positions.size()) + " vertices, " +
            std::to_string(source.triangles.size()) + " triangles after welding)\n"
            "by oph-simplify-mesh (assets/tools/simplify_mesh.cpp, meshoptimizer " +
            std::to_string(MESHOPTIMIZER_VERSION / 1000) + "." + std::to_string(MESHOPTIMIZER_VERSION % 1000 / 10) +
            " meshopt_simplify) --vertices " + std::to_string(want) +
            "; regenerate with assets/tools/regenerate.sh.\n"
            "Result: " + std::to_string(result.positions.size()) + " vertices, " +
            std::to_string(result.triangles.size()) + " triangles (target index count " +
            std::to_string(best.target) + "), error " + fmt(best.error) +
            " relative = " + fmt(abs_error) + " in the input's units.\n"
            "Vertex positions are a subset of the input's as loaded (assimp reads float32, so a few differ from\n"
            "the input's text in the 8th significant digit). Boundary edges: " +
            std::to_string(top.boundary_edges) + ", non-manifold edges: " + std::to_string(top.nonmanifold_edges) +
            ", zero-area triangles: " + std::to_string(zero_area) + ".\n"
            "Enclosed volume " + fmt(v1) + " (input " + fmt(v0) + ", ratio " + fmt(v1 / v0) +
            "), in the input's units.";
        oph::save_obj(result, out, header);
        std::printf("%s: %zu vertices, %zu triangles (asked %zu; input %zu/%zu), error %s, volume ratio %s, "
                    "boundary edges %zu, non-manifold %zu, zero-area %zu\n",
                    out.c_str(), result.positions.size(), result.triangles.size(), want,
                    source.positions.size(), source.triangles.size(), fmt(best.error).c_str(),
                    fmt(v1 / v0).c_str(), top.boundary_edges, top.nonmanifold_edges, zero_area);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
        return 1;
    }
    return 0;
}
