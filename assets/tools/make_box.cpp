// oph-make-box: writes the paper's soft box as a triangle surface.
//
//   oph-make-box OUT [--size 0.02] [--cells 4]
//
// A cube of side `size` metres centred at the origin (scenes place it). Its surface is the
// boundary of a regular (cells+1)^3 lattice: every face is a cells x cells grid of squares,
// each split into two triangles, the diagonal alternating in a checkerboard so the surface
// has the cube's mirror symmetries. Triangles are counter-clockwise seen from outside.
// With the defaults: 98 surface vertices and 192 triangles; the paper's "125 vertices" is
// the whole 5 x 5 x 5 lattice, 98 on the surface plus 27 inside.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "engine/mesh.hpp"

namespace {

void usage(const char* argv0) {
    std::fprintf(stderr, "usage: %s OUT [--size METRES (0.02)] [--cells N (4)]\n", argv0);
}

bool parse_double(const char* s, double& out) {
    char* end = nullptr;
    out = std::strtod(s, &end);
    return end != s && *end == '\0' && std::isfinite(out);
}

bool parse_int(const char* s, int& out) {
    char* end = nullptr;
    const long v = std::strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < 1 || v > 1000) return false;
    out = static_cast<int>(v);
    return true;
}

oph::TriMesh make_box(double size, int cells) {
    const int n = cells + 1;
    oph::TriMesh mesh;
    // Index of every lattice point on the surface; -1 inside.
    std::vector<int> index(static_cast<std::size_t>(n * n * n), -1);
    auto at = [&](int i, int j, int k) -> int& {
        return index[static_cast<std::size_t>((i * n + j) * n + k)];
    };
    // size * (2i - cells) / (2 cells): one rounding, so the midplane is exactly 0 and the
    // faces are exactly +-size/2.
    auto coord = [&](int i) { return size * static_cast<double>(2 * i - cells) / static_cast<double>(2 * cells); };
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            for (int k = 0; k < n; ++k) {
                const bool surface = i == 0 || j == 0 || k == 0 || i == cells || j == cells || k == cells;
                if (!surface) continue;
                at(i, j, k) = static_cast<int>(mesh.positions.size());
                mesh.positions.emplace_back(coord(i), coord(j), coord(k));
            }
        }
    }

    // Six faces: normal axis a, on the low (side 0) or high (side cells) end; u and v are
    // the other two axes.
    for (int a = 0; a < 3; ++a) {
        const int u = (a + 1) % 3;
        const int v = (a + 2) % 3;
        for (int side : {0, cells}) {
            const oph::Vec3 outward = oph::Vec3::Unit(a) * (side == 0 ? -1.0 : 1.0);
            auto vertex = [&](int pu, int pv) {
                int ijk[3];
                ijk[a] = side;
                ijk[u] = pu;
                ijk[v] = pv;
                return at(ijk[0], ijk[1], ijk[2]);
            };
            auto emit = [&](int p, int q, int r) {
                const oph::Vec3& A = mesh.positions[static_cast<std::size_t>(p)];
                const oph::Vec3& B = mesh.positions[static_cast<std::size_t>(q)];
                const oph::Vec3& C = mesh.positions[static_cast<std::size_t>(r)];
                if ((B - A).cross(C - A).dot(outward) > 0.0) {
                    mesh.triangles.push_back({p, q, r});
                } else {
                    mesh.triangles.push_back({p, r, q});
                }
            };
            for (int iu = 0; iu < cells; ++iu) {
                for (int iv = 0; iv < cells; ++iv) {
                    const int p00 = vertex(iu, iv);
                    const int p10 = vertex(iu + 1, iv);
                    const int p01 = vertex(iu, iv + 1);
                    const int p11 = vertex(iu + 1, iv + 1);
                    if ((iu + iv) % 2 == 0) {  // diagonal p00-p11
                        emit(p00, p10, p11);
                        emit(p00, p11, p01);
                    } else {  // diagonal p10-p01
                        emit(p00, p10, p01);
                        emit(p10, p11, p01);
                    }
                }
            }
        }
    }
    return mesh;
}

}  // namespace

int main(int argc, char** argv) {
    std::string out;
    double size = 0.02;
    int cells = 4;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--size" && i + 1 < argc) {
            if (!parse_double(argv[++i], size) || !(size > 0.0)) {
                std::fprintf(stderr, "%s: --size needs a positive number of metres, got '%s'\n", argv[0], argv[i]);
                return 2;
            }
        } else if (arg == "--cells" && i + 1 < argc) {
            if (!parse_int(argv[++i], cells)) {
                std::fprintf(stderr, "%s: --cells needs an integer from 1 to 1000, got '%s'\n", argv[0], argv[i]);
                return 2;
            }
        } else if (arg == "-h" || arg == "--help") {
            usage(argv[0]);
            return 0;
        } else if (!arg.empty() && arg[0] != '-' && out.empty()) {
            out = arg;
        } else {
            std::fprintf(stderr, "%s: unexpected argument '%s'\n", argv[0], arg.c_str());
            usage(argv[0]);
            return 2;
        }
    }
    if (out.empty()) {
        usage(argv[0]);
        return 2;
    }

    try {
        oph::TriMesh mesh = make_box(size, cells);
        oph::compute_vertex_normals(mesh);
        const std::string problem = oph::mesh_problem(mesh);
        if (!problem.empty()) throw oph::MeshError("generated box: " + problem);
        const int lattice = (cells + 1) * (cells + 1) * (cells + 1);
        const int interior = (cells - 1) * (cells - 1) * (cells - 1);
        char size_text[64];
        std::snprintf(size_text, sizeof size_text, "%.9g", size);
        char volume_text[64];
        std::snprintf(volume_text, sizeof volume_text, "%.9g", oph::enclosed_volume(mesh));
        const std::string header =
            "Soft box of Ding, Mitake & Hasegawa (2015): a cube of side " + std::string(size_text) +
            " m, centred at the origin (scenes place it).\n"
            "Written by oph-make-box (assets/tools/make_box.cpp): --size " + size_text + " --cells " +
            std::to_string(cells) + "; regenerate with assets/tools/regenerate.sh.\n"
            "Surface of a regular " + std::to_string(cells + 1) + "x" + std::to_string(cells + 1) + "x" +
            std::to_string(cells + 1) + " lattice: each face a " + std::to_string(cells) + "x" +
            std::to_string(cells) + " grid of squares, two triangles each, diagonals in a checkerboard.\n"
            "The whole lattice has " + std::to_string(lattice) + " points (the paper's vertex count): " +
            std::to_string(mesh.positions.size()) + " on this surface + " + std::to_string(interior) +
            " interior points, which are not part of the surface mesh.\n"
            "Triangles counter-clockwise seen from outside; enclosed volume " + volume_text + " m^3.";
        oph::save_obj(mesh, out, header);
        std::printf("%s: %zu vertices, %zu triangles, side %s m, volume %s m^3\n", out.c_str(),
                    mesh.positions.size(), mesh.triangles.size(), size_text, volume_text);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
        return 1;
    }
    return 0;
}
