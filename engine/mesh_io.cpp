// load_mesh: any format assimp reads, merged into one welded, validated triangle mesh.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "engine/mesh.hpp"

namespace oph {
namespace {

// assimp (as packaged) stores coordinates as float. A text file's "0.005" arrives as the
// float nearest 0.005; widening that float directly would give 0.004999999888241291. Going
// through the float's shortest round-trip decimal gives back 0.005 exactly as a double, and
// for binary sources it moves the value by less than half a float ulp. Not always exact for
// text: assimp's own decimal parser is sometimes one float ulp off (for bunny.obj, about 1 in 16
// coordinates read back as e.g. 2.4959369 for 2.495937), so loaded coordinates carry float
// precision (about 1e-7 relative) whatever the file holds.
double widen(float f) {
    if (!std::isfinite(f)) return static_cast<double>(f);
    char buf[32];
    const auto written = std::to_chars(buf, buf + sizeof buf, f);
    if (written.ec != std::errc()) return static_cast<double>(f);
    double d = 0.0;
    const auto read = std::from_chars(buf, written.ptr, d);
    if (read.ec != std::errc()) return static_cast<double>(f);
    return d;
}

std::string format_coord(const Vec3& p) {
    std::string s = "(";
    for (int i = 0; i < 3; ++i) {
        if (i > 0) s += ", ";
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, p[i]);
        s.append(buf, r.ptr);
    }
    return s + ")";
}

struct Affine {
    Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
    Vec3 offset = Vec3::Zero();
    bool identity = true;
};

Affine to_affine(const aiMatrix4x4& m) {
    Affine a;
    const float* rows[3] = {m[0], m[1], m[2]};
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) a.linear(r, c) = widen(rows[r][c]);
        a.offset[r] = widen(rows[r][3]);
    }
    a.identity = m.IsIdentity();
    return a;
}

Affine compose(const Affine& parent, const Affine& child) {
    if (child.identity) return parent;
    if (parent.identity) return child;
    Affine a;
    a.linear = parent.linear * child.linear;
    a.offset = parent.linear * child.offset + parent.offset;
    a.identity = false;
    return a;
}

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
    throw MeshError(path + ": " + problem);
}

std::string plural(std::size_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
}

// ---- load_mesh, step by step --------------------------------------------------------------

void check_options(const std::string& path, const MeshLoadOptions& options) {
    if (!(options.weld_tolerance >= 0.0) || !std::isfinite(options.weld_tolerance)) {
        fail(path, "weld_tolerance must be a finite number >= 0 (got " +
                       std::to_string(options.weld_tolerance) + ")");
    }
}

// The file itself: there, a file, readable and not empty.
void check_file(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) fail(path, "file not found");
    if (fs::is_directory(status)) fail(path, "is a directory, not a mesh file");
    {
        std::ifstream probe(path, std::ios::binary);
        if (!probe) fail(path, "cannot open the file for reading");
    }
    const auto size = fs::file_size(path, ec);
    if (!ec && size == 0) fail(path, "file is empty (contains no geometry)");
}

// ---- OFF: checked before assimp reads it ------------------------------------------------

// A run of '\r' and '\n' ends a line, and blank lines are skipped, as assimp reads OFF lists.
std::vector<std::string_view> text_lines(std::string_view text) {
    std::vector<std::string_view> lines;
    std::size_t at = 0;
    while (at < text.size()) {
        const std::size_t end = std::min(text.find_first_of("\r\n", at), text.size());
        if (end > at) lines.push_back(text.substr(at, end - at));
        at = end + 1;
    }
    return lines;
}

std::vector<std::string_view> words_of(std::string_view line) {
    std::vector<std::string_view> words;
    std::size_t at = 0;
    while ((at = line.find_first_not_of(" \t", at)) != std::string_view::npos) {
        const std::size_t end = std::min(line.find_first_of(" \t", at), line.size());
        words.push_back(line.substr(at, end - at));
        at = end;
    }
    return words;
}

bool comment_or_blank(std::string_view line) {
    const std::vector<std::string_view> w = words_of(line);
    return w.empty() || w.front().front() == '#';
}

// The first word of the text, comment lines skipped ("" when there is none).
std::string_view first_word(std::string_view text) {
    for (std::string_view line : text_lines(text.substr(0, 4096)))
        if (!comment_or_blank(line)) return words_of(line).front();
    return {};
}

bool is_off(const std::string& extension, std::string_view text) {
    std::string ext = extension;
    for (char& c : ext) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    return ext == "off" || first_word(text).ends_with("OFF");
}

// An unsigned decimal integer (digits only), or -1 for anything else or beyond 10^9.
long long plain_count(std::string_view w) {
    if (w.empty() || w.size() > 9) return -1;
    long long v = 0;
    for (char c : w) {
        if (c < '0' || c > '9') return -1;
        v = v * 10 + (c - '0');
    }
    return v;
}

bool is_number(std::string_view w) {
    double d = 0.0;
    if (!w.empty() && w.front() == '+') w.remove_prefix(1);
    const auto r = std::from_chars(w.data(), w.data() + w.size(), d);
    return r.ec == std::errc() && r.ptr == w.data() + w.size();
}

// Debian's assimp (5.2) crashes on an OFF file with more malformed face lines than faces
// declared: each one lowers the face count, which wraps around, and the next step reads far
// past the face array (fuzz/corpus/mesh/finding-off-face-count-wraps.off); a face list cut
// short leaves faces without indices. So OFF text is checked first, strictly: an optional
// keyword OFF (with the prefixes ST, C, N), the vertex and face counts, then that many vertex
// lines of at least three numbers and that many face lines "n i_1 ... i_n" (n in 1..9, every
// index below the vertex count), with no comment or NUL inside the lists.
void check_off_text(const std::string& path, std::string_view text) {
    auto refuse = [&](const std::string& what) { fail(path, "OFF: " + what); };
    if (text.find('\0') != std::string_view::npos) refuse("the text holds a NUL byte");
    const std::vector<std::string_view> lines = text_lines(text);
    std::size_t k = 0;
    while (k < lines.size() && comment_or_blank(lines[k])) ++k;
    if (k == lines.size()) refuse("no header");
    std::vector<std::string_view> header = words_of(lines[k++]);
    if (header.front().ends_with("OFF")) {
        const std::string_view prefix = header.front().substr(0, header.front().size() - 3);
        if (!(prefix.empty() || prefix == "C" || prefix == "N" || prefix == "CN" || prefix == "ST" ||
              prefix == "STC" || prefix == "STN" || prefix == "STCN"))
            refuse("header keyword '" + std::string(header.front()) + "' is not supported (OFF, COFF, NOFF, STOFF)");
        header.erase(header.begin());
        if (header.empty()) {
            while (k < lines.size() && comment_or_blank(lines[k])) ++k;
            if (k == lines.size()) refuse("no vertex and face counts after the header");
            header = words_of(lines[k++]);
        }
    }
    const long long vertices = header.size() >= 2 ? plain_count(header[0]) : -1;
    const long long faces = header.size() >= 2 ? plain_count(header[1]) : -1;
    if (vertices < 1 || faces < 1)
        refuse("expected the vertex and face counts (at least 1 each), found '" +
               std::string(header.empty() ? "" : header.front()) + "'");
    if (static_cast<std::size_t>(vertices + faces) > lines.size() - k)
        refuse("the header declares " + std::to_string(vertices) + " vertices and " + std::to_string(faces) +
               " faces, the file has only " + std::to_string(lines.size() - k) + " lines after it");
    for (long long v = 0; v < vertices; ++v, ++k) {
        const std::vector<std::string_view> w = words_of(lines[k]);
        if (w.size() < 3 || !is_number(w[0]) || !is_number(w[1]) || !is_number(w[2]))
            refuse("vertex " + std::to_string(v) + ": expected three numbers, found '" + std::string(lines[k]) + "'");
    }
    for (long long f = 0; f < faces; ++f, ++k) {
        const std::vector<std::string_view> w = words_of(lines[k]);
        const long long n = w.empty() ? -1 : plain_count(w[0]);
        bool ok = n >= 1 && n <= 9 && static_cast<long long>(w.size()) > n;
        for (long long c = 1; ok && c <= n; ++c) {
            const long long idx = plain_count(w[static_cast<std::size_t>(c)]);
            ok = idx >= 0 && idx < vertices;
        }
        if (!ok)
            refuse("face " + std::to_string(f) + ": expected a count n in 1..9 and n vertex indices below " +
                   std::to_string(vertices) + ", found '" + std::string(lines[k]) + "'");
    }
}

// ---- PLY: the header checked before assimp reads it ---------------------------------------

// A PLY file's start is read for its header (real headers take well under 1 KiB).
constexpr std::size_t kPlyHeaderScan = std::size_t{1} << 20;

bool ply_type(std::string_view w) {
    static constexpr std::string_view kTypes[] = {"char",  "uchar",  "short", "ushort", "int",   "uint",
                                                  "float", "double", "int8",  "uint8",  "int16", "uint16",
                                                  "int32", "uint32", "float32", "float64"};
    for (std::string_view t : kTypes)
        if (w.size() == t.size() &&
            std::equal(w.begin(), w.end(), t.begin(), [](char a, char b) { return (a | 0x20) == b; }))
            return true;
    return false;
}

// Debian's assimp (5.2) mishandles PLY headers: one without an "end_header" line makes it
// loop forever (fuzz/corpus/mesh/finding-ply-without-end-header.ply), and a damaged one (a
// property of no type, an element declared twice) made it free memory it never allocated
// (finding-ply-bad-free.ply). So the header is checked first, line by line, against the
// PLY grammar: "ply", one "format ascii|binary_little_endian|binary_big_endian VERSION",
// "comment ..." and "obj_info ..." lines, "element NAME COUNT" (each name once), "property
// TYPE NAME" or "property list TYPE TYPE NAME" after an element, and "end_header". `head`
// is the start of the file; lines end at '\n' or '\r', as assimp reads them.
void check_ply_header(const std::string& path, std::string_view head) {
    if (!head.starts_with("ply")) return;
    auto refuse = [&](int line, const std::string& what) {
        fail(path, "PLY header line " + std::to_string(line) + ": " + what);
    };
    std::vector<std::string_view> elements;
    bool format = false;
    int line_no = 0;
    std::size_t at = 0;
    while (at < head.size()) {
        std::size_t end = head.find_first_of("\r\n", at);
        if (end == std::string_view::npos) end = head.size();
        const std::string_view line = head.substr(at, end - at);
        at = end + 1;
        if (end < head.size() && head[end] == '\r' && at < head.size() && head[at] == '\n') ++at;  // one CRLF line
        ++line_no;
        if (line.find('\0') != std::string_view::npos) refuse(line_no, "holds a NUL byte");
        const std::vector<std::string_view> w = words_of(line);
        auto shown = [&] {  // (appended, not "'" + ...: GCC 12's -Wrestrict misfires on that)
            std::string q(1, '\'');
            q.append(line.substr(0, 80));
            q.push_back('\'');
            return q;
        };
        if (line_no == 1) {
            if (w.size() != 1 || w[0] != "ply") refuse(line_no, "expected 'ply', found " + shown());
            continue;
        }
        if (w.empty()) continue;
        if (w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "end_header") {
            if (w.size() != 1) refuse(line_no, "expected 'end_header' alone, found " + shown());
            if (!format) refuse(line_no, "the header has no format line");
            return;
        }
        if (w[0] == "format") {
            if (format) refuse(line_no, "a second format line");
            if (w.size() != 3 || !(w[1] == "ascii" || w[1] == "binary_little_endian" || w[1] == "binary_big_endian") ||
                !is_number(w[2]))
                refuse(line_no, "expected 'format ascii|binary_little_endian|binary_big_endian 1.0', found " + shown());
            format = true;
        } else if (w[0] == "element") {
            if (w.size() != 3 || plain_count(w[2]) < 0) refuse(line_no, "expected 'element NAME COUNT', found " + shown());
            if (std::find(elements.begin(), elements.end(), w[1]) != elements.end())
                refuse(line_no, "element '" + std::string(w[1]) + "' is declared twice");
            elements.push_back(w[1]);
        } else if (w[0] == "property") {
            if (elements.empty()) refuse(line_no, "a property before any element");
            const bool list = w.size() == 5 && w[1] == "list" && ply_type(w[2]) && ply_type(w[3]);
            if (!list && !(w.size() == 3 && ply_type(w[1])))
                refuse(line_no, "expected 'property TYPE NAME' or 'property list TYPE TYPE NAME', found " + shown());
        } else {
            refuse(line_no, "expected format, element, property, comment or end_header, found " + shown());
        }
    }
    fail(path, "PLY header has no end_header line" +
                   std::string(head.size() >= kPlyHeaderScan ? " in its first 1 MiB" : "") +
                   " (a truncated or damaged header)");
}

// ---- before assimp: the formats it mishandles ---------------------------------------------

void check_before_import(const std::string& path, const std::string& extension, std::string_view bytes) {
    check_ply_header(path, bytes);
    if (is_off(extension, bytes)) check_off_text(path, bytes);
}

// What check_before_import needs of a file: all of an OFF file, the first kPlyHeaderScan
// bytes of a PLY file, the first few bytes of any other.
std::string bytes_to_check(const std::string& path, const std::string& extension) {
    std::ifstream in(path, std::ios::binary);
    std::string head(4096, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    if (is_off(extension, head)) {
        std::ifstream all(path, std::ios::binary);
        return {std::istreambuf_iterator<char>(all), std::istreambuf_iterator<char>()};
    }
    if (head.starts_with("ply") && head.size() == 4096) {
        head.resize(kPlyHeaderScan);
        in.read(head.data() + 4096, static_cast<std::streamsize>(kPlyHeaderScan - 4096));
        head.resize(4096 + static_cast<std::size_t>(in.gcount()));
    }
    return head;
}

// No JoinIdenticalVertices: STL stores three vertices per face and some formats split
// vertices by attribute, so welding is done below, on positions only, with a relative
// tolerance. No FindDegenerates either: it would turn zero-area triangles into lines.
constexpr unsigned kImportSteps = aiProcess_Triangulate | aiProcess_SortByPType;

// The format of bytes in memory: letters and digits, as a file extension.
void check_format(const std::string& name, const std::string& format) {
    const bool plain = !format.empty() && format.size() <= 16 &&
                       std::all_of(format.begin(), format.end(), [](char c) {
                           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
                       });
    if (!plain) fail(name, "format = '" + format + "': expected a file extension such as 'obj', 'ply' or 'off'");
}

// What assimp parsed (owned by `importer`); at least one mesh.
const aiScene& checked_scene(const std::string& path, const aiScene* scene, Assimp::Importer& importer) {
    if (scene == nullptr) {
        const std::string why = importer.GetErrorString();
        fail(path, "cannot read the mesh (unreadable or unparseable): " +
                       (why.empty() ? std::string("assimp gave no reason") : why));
    }
    if (scene->mNumMeshes == 0 || scene->mMeshes == nullptr) {
        fail(path, "contains no geometry (assimp found no mesh: nothing in the file was "
                   "recognised as vertices and faces)");
    }
    return *scene;
}

// The meshes as the importer delivered them, before any post-processing step sees them:
// every face has vertex indices and every index names a vertex of its mesh. Debian's assimp
// is built with its assertions on, and its steps trust the importers: a face without indices
// (a truncated OFF file gives them) made Triangulate abort the whole program, and a
// polygon's index past the vertices would be read there. The primitive types, which the
// steps also trust, are recomputed from the faces.
void check_imported_faces(const std::string& path, aiScene& scene) {
    for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
        aiMesh* mesh = scene.mMeshes[m];
        if (mesh == nullptr) continue;
        const std::string name = "mesh \"" + std::string(mesh->mName.C_Str()) + "\"";
        if ((mesh->mNumVertices > 0 && mesh->mVertices == nullptr) || (mesh->mNumFaces > 0 && mesh->mFaces == nullptr))
            fail(path, name + " declares vertices or faces the importer did not deliver");
        unsigned types = 0;
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const aiFace& face = mesh->mFaces[f];
            if (face.mNumIndices == 0 || face.mIndices == nullptr)
                fail(path, "face " + std::to_string(f) + " of " + name + " has no vertex indices (a truncated file?)");
            for (unsigned c = 0; c < face.mNumIndices; ++c)
                if (face.mIndices[c] >= mesh->mNumVertices)
                    fail(path, "a face of " + name + " references vertex " + std::to_string(face.mIndices[c]) + " of " +
                                   std::to_string(mesh->mNumVertices));
            types |= face.mNumIndices == 1   ? aiPrimitiveType_POINT
                     : face.mNumIndices == 2 ? aiPrimitiveType_LINE
                     : face.mNumIndices == 3 ? aiPrimitiveType_TRIANGLE
                                             : aiPrimitiveType_POLYGON;
        }
        if (types != 0) mesh->mPrimitiveTypes = types;  // (a mesh without faces keeps the importer's)
    }
}

// `raw` (imported with no post-processing) checked, then triangulated and split by type.
const aiScene& processed_scene(const std::string& path, const aiScene* raw, Assimp::Importer& importer) {
    // the scene is the importer's to change until it is destroyed: the steps do the same
    check_imported_faces(path, const_cast<aiScene&>(checked_scene(path, raw, importer)));
    return checked_scene(path, importer.ApplyPostProcessing(kImportSteps), importer);
}

// Points, lines or polygons left after triangulation: refused, counted by kind.
void check_triangles_only(const std::string& path, const aiScene& scene) {
    std::size_t points = 0, lines = 0, polygons = 0, triangle_faces = 0;
    for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
        const aiMesh* mesh = scene.mMeshes[m];
        if (mesh == nullptr) continue;
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const unsigned k = mesh->mFaces[f].mNumIndices;
            if (k == 3) ++triangle_faces;
            else if (k == 1) ++points;
            else if (k == 2) ++lines;
            else ++polygons;
        }
    }
    if (points + lines + polygons == 0) return;
    std::string what;
    auto add = [&](std::size_t count, const char* one, const char* many) {
        if (count == 0) return;
        if (!what.empty()) what += ", ";
        what += plural(count, one, many);
    };
    add(points, "point", "points");
    add(lines, "line", "lines");
    add(polygons, "untriangulated polygon", "untriangulated polygons");
    what += triangle_faces == 0 ? std::string(" and no triangles")
                                : " besides " + plural(triangle_faces, "triangle", "triangles");
    fail(path, "contains non-triangle primitives (" + what + "); only triangle surfaces are supported");
}

// One mesh instance appended to `out` in world coordinates (a mirroring transform flips
// the winding back).
void append_instance(const std::string& path, const aiMesh* mesh, const Affine& xf, TriMesh& out,
                     MeshLoadStats& stats) {
    if (mesh == nullptr || mesh->mVertices == nullptr) return;
    const std::size_t base = out.positions.size();
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D& q = mesh->mVertices[v];
        Vec3 p(widen(q.x), widen(q.y), widen(q.z));
        if (!xf.identity) p = xf.linear * p + xf.offset;
        out.positions.push_back(p);
    }
    const bool mirror = !xf.identity && xf.linear.determinant() < 0.0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        std::array<int, 3> tri{};
        for (int c = 0; c < 3; ++c) {
            const unsigned idx = face.mIndices[c];
            if (idx >= mesh->mNumVertices) {
                fail(path, "a face of mesh \"" + std::string(mesh->mName.C_Str()) +
                               "\" references vertex " + std::to_string(idx) + " of " +
                               std::to_string(mesh->mNumVertices));
            }
            tri[static_cast<std::size_t>(c)] = static_cast<int>(base + idx);
        }
        if (mirror) std::swap(tri[1], tri[2]);
        out.triangles.push_back(tri);
    }
    ++stats.source_meshes;
}

// Every mesh instance of the node tree, in file order, then the meshes no node uses.
TriMesh merge_instances(const std::string& path, const aiScene& scene, MeshLoadStats& stats) {
    TriMesh out;
    std::vector<bool> referenced(scene.mNumMeshes, false);
    if (scene.mRootNode != nullptr) {
        struct Item {
            const aiNode* node;
            Affine parent;
        };
        std::vector<Item> stack{{scene.mRootNode, Affine{}}};
        std::size_t visited = 0;
        while (!stack.empty()) {
            const Item item = stack.back();
            stack.pop_back();
            if (item.node == nullptr || ++visited > 1'000'000) continue;  // guard against cycles
            const Affine xf = compose(item.parent, to_affine(item.node->mTransformation));
            for (unsigned i = 0; i < item.node->mNumMeshes; ++i) {
                const unsigned m = item.node->mMeshes[i];
                if (m >= scene.mNumMeshes) continue;
                referenced[m] = true;
                append_instance(path, scene.mMeshes[m], xf, out, stats);
            }
            // Children pushed in reverse so they are merged in file order.
            for (unsigned c = item.node->mNumChildren; c-- > 0;) {
                stack.push_back({item.node->mChildren[c], xf});
            }
        }
    }
    for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
        if (!referenced[m]) append_instance(path, scene.mMeshes[m], Affine{}, out, stats);  // outside the tree
    }
    stats.raw_vertices = static_cast<int>(out.positions.size());
    stats.raw_triangles = static_cast<int>(out.triangles.size());
    if (out.positions.empty() || out.triangles.empty()) {
        fail(path, "contains no geometry (" + plural(out.positions.size(), "vertex", "vertices") +
                       ", " + plural(out.triangles.size(), "triangle", "triangles") + ")");
    }
    return out;
}

// Finite coordinates, a nonzero extent, no zero-area triangle (tested before welding,
// which could hide it as "all collapsed").
void check_values(const std::string& path, const TriMesh& mesh) {
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        const Vec3& p = mesh.positions[i];
        if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
            fail(path, "vertex " + std::to_string(i) + " has a non-finite coordinate " + format_coord(p));
        }
    }
    const double diag = bounds(mesh.positions).diagonal();
    if (!(diag > 0.0)) {
        fail(path, "degenerate: zero bounding-box extent (all " +
                       plural(mesh.positions.size(), "vertex coincides", "vertices coincide") + ")");
    }
    TriMesh probe;  // mesh_problem's area test, on positions and triangles only
    probe.positions = mesh.positions;
    probe.triangles = mesh.triangles;
    const std::string problem = mesh_problem(probe);
    if (problem.rfind("degenerate", 0) == 0) fail(path, problem);
}

// Welds vertices closer than the tolerance and drops the triangles that collapse.
void weld(const std::string& path, const MeshLoadOptions& options, TriMesh& mesh, MeshLoadStats& stats) {
    const std::size_t before = mesh.triangles.size();
    stats.collapsed_triangles = weld_vertices(mesh, options.weld_tolerance);
    if (mesh.triangles.empty()) {
        fail(path, "degenerate: every one of its " + plural(before, "triangle", "triangles") +
                       " collapsed when welding vertices closer than " +
                       std::to_string(options.weld_tolerance) + " x the bounding-box diagonal");
    }
}

// Drops the vertices no triangle uses, keeping the others' order.
void drop_unreferenced_vertices(TriMesh& mesh, MeshLoadStats& stats) {
    std::vector<int> remap(mesh.positions.size(), -1);
    for (const auto& tri : mesh.triangles)
        for (int k : tri) remap[static_cast<std::size_t>(k)] = 0;
    int next = 0;
    for (std::size_t i = 0; i < remap.size(); ++i) {
        if (remap[i] == 0) {
            remap[i] = next;
            mesh.positions[static_cast<std::size_t>(next)] = mesh.positions[i];
            ++next;
        }
    }
    stats.unreferenced_vertices = static_cast<int>(mesh.positions.size()) - next;
    mesh.positions.resize(static_cast<std::size_t>(next));
    for (auto& tri : mesh.triangles)
        for (int& k : tri) k = remap[static_cast<std::size_t>(k)];
}

// The rest of loading, the same for a file and for bytes in memory.
TriMesh mesh_of(const std::string& path, const aiScene& scene, const MeshLoadOptions& options,
                MeshLoadStats& stats) {
    check_triangles_only(path, scene);
    TriMesh out = merge_instances(path, scene, stats);
    check_values(path, out);
    weld(path, options, out, stats);
    drop_unreferenced_vertices(out, stats);
    stats.welded_vertices = static_cast<int>(out.positions.size());
    compute_vertex_normals(out);
    const std::string problem = mesh_problem(out);
    if (!problem.empty()) fail(path, problem);
    return out;
}

}  // namespace

TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options) {
    MeshLoadStats stats;
    return load_mesh(path, options, stats);
}

TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options, MeshLoadStats& stats) {
    stats = MeshLoadStats{};
    check_options(path, options);
    check_file(path);
    const std::string dotted = std::filesystem::path(path).extension().string();
    const std::string extension = dotted.empty() ? dotted : dotted.substr(1);
    check_before_import(path, extension, bytes_to_check(path, extension));
    Assimp::Importer importer;
    const aiScene& scene = processed_scene(path, importer.ReadFile(path, 0), importer);
    return mesh_of(path, scene, options, stats);
}

TriMesh load_mesh_from_memory(std::span<const std::uint8_t> bytes, const std::string& format,
                              const std::string& name, const MeshLoadOptions& options) {
    MeshLoadStats stats;
    return load_mesh_from_memory(bytes, format, name, options, stats);
}

TriMesh load_mesh_from_memory(std::span<const std::uint8_t> bytes, const std::string& format,
                              const std::string& name, const MeshLoadOptions& options, MeshLoadStats& stats) {
    stats = MeshLoadStats{};
    check_options(name, options);
    check_format(name, format);
    if (bytes.empty()) fail(name, "is empty (contains no geometry)");
    check_before_import(name, format, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    Assimp::Importer importer;
    const aiScene* raw = importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0, format.c_str());
    return mesh_of(name, processed_scene(name, raw, importer), options, stats);
}

}  // namespace oph
