// The scene library: one place that builds the worlds the app, the CLI, the tests, the
// benchmarks and the snapshots run, so CI checks exactly what a user sees. Scenes are TOML
// files (docs/scenes.md lists every key); the shipped ones live in assets/scenes/.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "engine/placement.hpp"

namespace oph {

/// How the user is coupled to the model (method.md section 4).
struct CouplingDesc {
    enum class Kind { None, ForceBased, HapticConstraint, Xpbd };
    Kind kind = Kind::None;
    double k_f_N_per_m = 300.0;   ///< virtual-coupling spring k_f
    double b_f_Ns_per_m = 0.0;    ///< virtual-coupling damper b_f
    double k_c = 0.225;           ///< haptic-constraint stiffness in [0, 1] (P1, P18)
    double proxy_radius_m = 0.001;
    bool force_shading = false;   ///< interpolated normals (Morgenbesser & Srinivasan 1996)
    double friction_static = 0.0; ///< μ_s of the proxy's friction cone
    double friction_dynamic = 0.0;///< μ_d <= μ_s
    double max_force_N = 20.0;    ///< clamp on the rendered force (never zeroed)
};

/// What drives the device end-point.
struct DeviceDesc {
    enum class Kind { None, Trajectory, SpidarSim, Mouse, Spidar };
    Kind kind = Kind::None;
    std::string trajectory;       ///< a built-in motion name or an absolute CSV path
    /// SPIDAR-G6 frame (spidar-sim, spidar): a name in assets/spidar/ or an absolute .toml path
    std::string frame = "X5";
    std::string port;             ///< spidar: the serial port ("" = probe every port)
    /// spidar: the longest wait for a tick's board replies (us); 0 = the driver's automatic
    /// budget (600 us plus each further board's wire time). Raise it for a USB adapter with
    /// a slow latency timer.
    long reply_timeout_us = 0;
    double haptic_rate_hz = 1000.0;
};

/// What a run writes.
struct RecordDesc {
    std::string csv_path;         ///< "" records nothing; absolute after loading
    double rate_hz = 1000.0;
    bool surface = false;         ///< the blended surface is wanted every step
};

/// Sleeping of resting, untouched objects.
struct SleepDesc {
    bool enabled = false;
    /// An object rests when every particle moves slower than this many object sizes per
    /// second (and turns slower than this many rad/s) for `time_s`.
    double speed_threshold_per_s = 1e-4;
    double time_s = 0.5;
};

struct Scene {
    std::string name;
    std::string description;
    std::string source_path;          ///< the file it came from
    std::vector<ObjectDesc> objects;  ///< each with the scene's solver and effects applied
    CouplingDesc coupling;
    DeviceDesc device;
    RecordDesc record;
    SleepDesc sleep;
};

/// A scene that cannot be used. what() is "FILE:LINE: KEY = VALUE: what was expected"
/// (or "FILE: ..." where no line applies).
class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The directory holding meshes/, scenes/ and spidar/: $OPH_ASSET_DIR if set; else, for an
/// installed program (PREFIX/bin), PREFIX/share/op-haptics/assets; else the source tree's.
std::string asset_dir();

/// Loads assets/<relative> (throws MeshError naming the file).
TriMesh load_asset_mesh(const std::string& relative);

/// Scales the mesh uniformly to the given height (m) and puts its bottom centre at `base`.
void fit_mesh(TriMesh& mesh, double height_m, const Vec3& base_m);

/// Names of the scenes shipped in assets/scenes/ (file stems), sorted.
std::vector<std::string> shipped_scene_names();

/// The stems of the .toml files in assets/<subdir>, sorted ("scenes", "spidar").
std::vector<std::string> asset_toml_names(const std::string& subdir);
/// `name_or_path` itself when it is a path (has a '/' or ends in .toml), else
/// assets/<subdir>/<name>.toml when that exists; else SceneError "unknown <what> 'NAME'
/// (shipped: ...)" with the closest shipped name.
std::string find_asset_toml(const std::string& name_or_path, const std::string& subdir, const std::string& what);

/// Parses and validates a scene file, loading its meshes. Throws SceneError.
Scene load_scene_file(const std::string& path);

/// A shipped scene by name (assets/scenes/NAME.toml), or any scene file by path (anything
/// containing '/' or ending in .toml). Throws SceneError listing the shipped names.
Scene find_scene(const std::string& name_or_path);

/// A shipped scene by name; the same as find_scene for names.
inline Scene builtin_scene(const std::string& name) { return find_scene(name); }

/// Compiles every object of the scene (build_model), prefixing errors with the scene file
/// and object. Throws SceneError.
std::vector<Model> build_models(const Scene& scene);

const char* to_string(CouplingDesc::Kind kind);
const char* to_string(DeviceDesc::Kind kind);

}  // namespace oph
