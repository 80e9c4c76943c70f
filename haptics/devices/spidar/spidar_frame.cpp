#include "haptics/devices/spidar/spidar_frame.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <Eigen/SVD>
#include <toml++/toml.h>

#include "engine/scene_reader.hpp"
#include "engine/scenes.hpp"
#include "haptics/devices/spidar/spidar_pose.hpp"

namespace oph::haptics {

namespace fs = std::filesystem;

Aabb SpidarFrame::box_m() const {
    Aabb b;
    b.lo = b.hi = motors[0].position_m;
    for (const SpidarMotor& m : motors) {
        b.lo = b.lo.cwiseMin(m.position_m);
        b.hi = b.hi.cwiseMax(m.position_m);
    }
    return b;
}

double SpidarFrame::max_volts(int motor) const {
    return std::min(volt_limit_V, tension_max_N * std::abs(motors[static_cast<std::size_t>(motor)].volts_per_newton));
}

std::string validate(const SpidarFrame& f) {
    std::ostringstream o;
    if (!(std::isfinite(f.tension_min_N) && f.tension_min_N >= 0.0))
        o << "tension_min_N = " << f.tension_min_N << ": expected a finite value >= 0 N";
    else if (!(std::isfinite(f.tension_max_N) && f.tension_max_N > f.tension_min_N))
        o << "tension_max_N = " << f.tension_max_N << ": expected a finite value > tension_min_N (" << f.tension_min_N
          << " N)";
    else if (!(f.volt_limit_V > 0.0))
        o << "volt_limit_V = " << f.volt_limit_V << ": expected > 0 V";
    if (!o.str().empty()) return o.str();
    for (int i = 0; i < kSpidarMotors; ++i) {
        const SpidarMotor& m = f.motors[static_cast<std::size_t>(i)];
        if (!m.position_m.allFinite() || !m.grip_point_m.allFinite())
            o << "motor[" << i << "]: position_m and grip_point_m must be finite";
        else if (m.position_m.cwiseAbs().maxCoeff() > kMaxFrameCoordinate_m ||
                 m.grip_point_m.cwiseAbs().maxCoeff() > kMaxFrameCoordinate_m)
            o << "motor[" << i << "]: position_m and grip_point_m must lie within +-" << kMaxFrameCoordinate_m
              << " m of the frame centre along every axis";
        else if (!(std::isfinite(m.metres_per_count) && std::abs(m.metres_per_count) > 0.0 &&
                   std::abs(m.metres_per_count) < 1e-2))
            o << "motor[" << i << "].metres_per_count = " << m.metres_per_count
              << ": expected a non-zero value with |x| < 0.01 m/count (signed: + when the count grows as "
                 "the string pays out)";
        else if (!(std::isfinite(m.volts_per_newton) && m.volts_per_newton != 0.0))
            o << "motor[" << i << "].volts_per_newton = " << m.volts_per_newton << ": expected a finite non-zero value";
        else if ((m.position_m - m.grip_point_m).norm() < 1e-3)
            o << "motor[" << i << "]: the motor is within 1 mm of its grip point at the centre pose";
        if (!o.str().empty()) return o.str();
    }
    const Aabb b = f.box_m();
    for (const SpidarMotor& m : f.motors)
        if (!(m.grip_point_m.array() > b.lo.array()).all() || !(m.grip_point_m.array() < b.hi.array()).all())
            return "a grip point lies outside the box of the motors: the grip must fit inside the frame";
    double radius = 0.0;  // m
    for (const SpidarMotor& m : f.motors) radius = std::max(radius, m.grip_point_m.norm());
    if (radius < kMinGripRadius_m) {
        o << "every grip_point_m is within " << 1e3 * kMinGripRadius_m
          << " mm of the grip centre: the grip has no size, so no torque can be rendered";
        return o.str();
    }
    // rank 6 at the centre pose: every wrench direction is reachable (method.md section 7)
    StructureMatrix w;
    structure_matrix(f, SpidarPose{}, w);
    Eigen::Matrix<double, 6, kSpidarMotors> scaled = w;
    scaled.bottomRows<3>() /= radius;  // torque rows in newtons at the grip's rim
    const Eigen::JacobiSVD<Eigen::Matrix<double, 6, kSpidarMotors>> svd(scaled);
    const auto& sv = svd.singularValues();
    int rank = 0;
    for (int i = 0; i < 6; ++i) rank += sv[i] > kMinRelativeSingularValue * sv[0] ? 1 : 0;
    if (rank < 6) {
        o << "the structure matrix W at the centre pose has rank " << rank
          << " (needs 6): the strings cannot hold the grip in every direction (re-pair the grip points)";
        return o.str();
    }
    return "";
}

namespace {

Vec3 require_vec3(TableReader& r, const std::string& key) {
    const auto v = r.vec3(key);
    if (!v) r.fail(key, "is required ([x, y, z] in metres)");
    if (v->cwiseAbs().maxCoeff() > kMaxFrameCoordinate_m) {
        std::ostringstream o;
        o << "expected every coordinate within +-" << kMaxFrameCoordinate_m << " m of the frame centre";
        r.fail(key, o.str());
    }
    return *v;
}

double require_number(TableReader& r, const std::string& key, const char* what) {
    const auto v = r.number(key);
    if (!v) r.fail(key, std::string("is required (") + what + ")");
    return *v;
}

SpidarFrame read_frame(const toml::table& root, const std::string& path) {
    SpidarFrame f;
    f.source_path = path;
    f.name = fs::path(path).stem().string();
    TableReader top(root, "", path);
    const toml::table* ft = top.table("frame");
    if (!ft) top.fail("frame", "a [frame] table is required (name, tension_min_N, tension_max_N)");
    {
        TableReader r(*ft, "frame", path);
        f.name = r.string("name").value_or(f.name);
        f.description = r.string("description").value_or("");
        f.tension_min_N = r.require_range("tension_min_N", require_number(r, "tension_min_N", "N"), 0.0, 100.0);
        f.tension_max_N = r.require_range("tension_max_N", require_number(r, "tension_max_N", "N"), 0.0, 1000.0, true);
        if (f.tension_max_N <= f.tension_min_N)
            r.fail("tension_max_N", "must exceed tension_min_N (" + std::to_string(f.tension_min_N) + " N)");
        if (const auto v = r.number("volt_limit_V")) f.volt_limit_V = r.require_range("volt_limit_V", *v, 0.0, 1000.0, true);
        r.finish();
    }
    const std::vector<const toml::table*> motors = top.tables("motor");
    if (motors.size() != static_cast<std::size_t>(kSpidarMotors)) {
        std::ostringstream o;
        o << path << ": a SPIDAR-G6 frame needs exactly " << kSpidarMotors << " [[motor]] tables, found "
          << motors.size();
        throw SceneError(o.str());
    }
    for (std::size_t i = 0; i < motors.size(); ++i) {
        TableReader r(*motors[i], "motor[" + std::to_string(i) + "]", path);
        SpidarMotor& m = f.motors[i];
        m.position_m = require_vec3(r, "position_m");
        m.grip_point_m = require_vec3(r, "grip_point_m");
        m.metres_per_count = require_number(r, "metres_per_count", "signed m per encoder count");
        if (m.metres_per_count == 0.0 || std::abs(m.metres_per_count) >= 1e-2)
            r.fail("metres_per_count", "expected a non-zero value with |x| < 0.01 m/count");
        m.volts_per_newton = require_number(r, "volts_per_newton", "signed V per N of tension");
        if (m.volts_per_newton == 0.0 || std::abs(m.volts_per_newton) > 100.0)
            r.fail("volts_per_newton", "expected a non-zero value with |x| <= 100 V/N");
        r.finish();
    }
    top.finish();
    if (const std::string e = validate(f); !e.empty()) throw SceneError(path + ": " + e);
    return f;
}

}  // namespace

SpidarFrame load_spidar_frame_file(const std::string& path) {
    return read_frame(parse_toml_file(path, "SPIDAR frame"), path);
}

SpidarFrame load_spidar_frame_text(std::string_view text, const std::string& path) {
    return read_frame(parse_toml_text(text, path), path);
}

std::vector<std::string> shipped_spidar_frames() { return asset_toml_names("spidar"); }

SpidarFrame find_spidar_frame(const std::string& name_or_path) {
    return load_spidar_frame_file(find_asset_toml(name_or_path, "spidar", "SPIDAR frame"));
}

}  // namespace oph::haptics
