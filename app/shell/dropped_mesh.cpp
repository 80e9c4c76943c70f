#include "app/shell/dropped_mesh.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace oph::app {

namespace fs = std::filesystem;

namespace {

std::string default_dir() {
    if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x) return (fs::path(x) / "op-haptics" / "dropped").string();
    if (const char* h = std::getenv("HOME"); h && *h) return (fs::path(h) / ".config" / "op-haptics" / "dropped").string();
    return "";
}

// a TOML basic string
std::string quoted(const std::string& s) {
    std::string out = "\"";
    for (const char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
    return out + "\"";
}

}  // namespace

bool is_mesh_file(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    for (const char* e : {".obj", ".ply", ".stl", ".off", ".gltf", ".glb", ".dae", ".fbx", ".3ds"})
        if (ext == e) return true;
    return false;
}

std::string write_mesh_scene(const std::string& mesh_path, const std::string& dir_in) {
    const std::string dir = dir_in.empty() ? default_dir() : dir_in;
    if (dir.empty())
        throw std::runtime_error("dropped '" + mesh_path + "': neither XDG_CONFIG_HOME nor HOME is set: no place for its scene file");
    for (const char c : mesh_path)
        if (c == '\n' || c == '\r') throw std::runtime_error("dropped '" + mesh_path + "': a path with a line break");
    std::error_code ec;
    const fs::path mesh = fs::absolute(mesh_path, ec);
    if (!fs::is_regular_file(mesh, ec))
        throw std::runtime_error("dropped '" + mesh_path + "': no such mesh file (nothing was written or loaded)");
    fs::create_directories(dir, ec);
    std::string stem = mesh.stem().string();
    for (char& c : stem)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
    // one scene per mesh path: two meshes of one name never share (or overwrite) a scene
    char tag[16];
    std::snprintf(tag, sizeof tag, "%08x", static_cast<unsigned>(std::hash<std::string>{}(mesh.string()) & 0xffffffffu));
    const fs::path scene = fs::path(dir) / ((stem.empty() ? std::string("mesh") : stem) + "-" + tag + ".toml");
    const fs::path tmp = scene.string() + ".tmp";
    std::ofstream out(tmp, std::ios::trunc);
    out << "# Written by op-haptics for a mesh dropped on its window: the default bunny's settings\n"
           "# on this mesh. Edit and drop it again (docs/scenes.md).\n\n"
           "[scene]\nname = " << quoted(stem) << "\ndescription = " << quoted("dropped mesh " + mesh.filename().string())
        << "\n\n[solver]\ndt_s = 0.01\niterations = 10\n\n[[object]]\nname = " << quoted(stem)
        << "\nmesh = " << quoted(mesh.string())
        << "\nfit_height_m = 0.08\nmass_kg = 0.05\nstiffness = 0.5\nparticles = 80\n"
           "  [[object.fixed]]\n  axis = \"y\"\n  below_m = 0.004\n";
    if (!out.flush()) throw std::runtime_error("dropped '" + mesh_path + "': cannot write " + tmp.string() + ": " + std::strerror(errno));
    out.close();
    fs::rename(tmp, scene, ec);
    if (ec) throw std::runtime_error("dropped '" + mesh_path + "': cannot write " + scene.string() + ": " + ec.message());
    return scene.string();
}

}  // namespace oph::app
