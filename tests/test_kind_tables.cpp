// The coupling table and the device table: every kind is listed once and every reader (the
// scene reader, the factory, the session, the app core) takes its kinds from the table. A
// device that only the tests know is registered and then used through every path a shipped
// one takes: the proof that adding a device is one file and one row.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <unistd.h>

#include "app/core/app_core.hpp"
#include "haptics/coupling/coupling.hpp"
#include "haptics/devices/registry/device_registry.hpp"
#include "haptics/scene/haptic_scene.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {
namespace {

namespace fs = std::filesystem;

// ---- a device only the tests know ----------------------------------------------------------

/// Puts the end-point exactly at the request's target (no hand, no dynamics) and keeps what
/// it is asked to render.
class HeldPointDevice final : public Device {
public:
    explicit HeldPointDevice(std::function<Vec3(double)> at) : at_(std::move(at)) {
        caps_ = virtual_capabilities("test: held point");
    }
    const DeviceCapabilities& capabilities() const override { return caps_; }
    DeviceSample read(double time_s) override {
        ++reads_;
        DeviceSample s;
        s.time_s = time_s;
        s.position_m = at_(time_s);
        return s;
    }
    void set_force(const Vec3& force_N) override { last_force_N_ = force_N; }
    const Vec3& last_force_N() const { return last_force_N_; }
    long reads() const { return reads_; }

private:
    std::function<Vec3(double)> at_;
    DeviceCapabilities caps_;
    Vec3 last_force_N_ = Vec3::Zero();
    long reads_ = 0;
};

const char* kTestKind = "test-held-point";

void register_test_device() {
    if (find_device_kind(kTestKind)) return;  // once per process (--gtest_repeat)
    DeviceKindInfo row;
    row.key = kTestKind;
    row.label = "test: held point";
    row.app_label = "test: held point";
    row.drive = DeviceDrive::Target;
    row.options = {"trajectory"};
    row.make = [](const DeviceRequest& q) -> std::unique_ptr<Device> {
        return std::make_unique<HeldPointDevice>(target_of(q));
    };
    register_device_kind(row);
}

std::string write_scene(const std::string& body) {
    const fs::path p = fs::temp_directory_path() / ("oph_kinds_" + std::to_string(::getpid()) + ".toml");
    std::ofstream(p) << "[[object]]\nmesh = \"" << asset_dir() << "/meshes/box.obj\"\nfit_height_m = 0.02\n"
                     << "mass_kg = 0.008\nparticles = 25\n" << body;
    return p.string();
}

TEST(DeviceTable, ARegisteredDeviceIsReadFromScenesBuiltAndDriven) {
    register_test_device();
    // the scene reader takes its kinds from the table
    const std::string path = write_scene(std::string("[coupling]\nkind = \"constraint\"\n[device]\nkind = \"") +
                                         kTestKind + "\"\ntrajectory = \"press\"\n");
    const HapticScene scene = load_haptic_scene(path);
    fs::remove(path);
    EXPECT_EQ(scene.device.kind, kTestKind);

    // the factory builds it; brought from 5 mm above to 2 mm inside the box's top, it is held
    // out by the coupling
    World world = make_haptic_world(scene, true);
    const Vec3 top = top_of(world.objects.front().model);
    DeviceRequest q = device_request(scene.device, Trajectory{});
    q.target = [top](double t) { return Vec3(top + Vec3(0.0, t < 0.1 ? 0.005 : -0.002, 0.0)); };
    std::unique_ptr<Device> device = make_device(q);
    auto* held = dynamic_cast<HeldPointDevice*>(device.get());
    ASSERT_NE(held, nullptr);
    SessionSettings ss;
    ss.coupling = scene.coupling;
    HapticSession session(world, *device, ss);
    session.run_lockstep(0.15);  // the soft box (K = 2.2 N/m) yields to the constraint within ~0.5 s
    EXPECT_GT(held->reads(), 140);
    EXPECT_GT(held->last_force_N().y(), 0.3) << "the proxy stays on the surface and pushes the device up";
    EXPECT_EQ(held->last_force_N(), session.force_N());
}

TEST(DeviceTable, ARegisteredDeviceReachesTheAppCoreAndTheMessages) {
    register_test_device();
    app::AppCore core(app::Runtime::Lockstep);
    app::AppParams p = app::AppCore::defaults_for("paper-box");
    p.device = kTestKind;
    core.load(p);
    EXPECT_EQ(core.device_capabilities().name, "test: held point");
    // an unknown kind lists every row, the registered one too
    DeviceRequest bad;
    bad.kind = "no-such-device";
    try {
        make_device(bad);
        FAIL();
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find(kTestKind), std::string::npos) << e.what();
    }
}

TEST(DeviceTable, KeysAreUniqueAndRegistrationIsChecked) {
    register_test_device();
    std::set<std::string> keys;
    for (const DeviceKindInfo& row : device_table()) {
        EXPECT_TRUE(keys.insert(row.key).second) << row.key;
        EXPECT_FALSE(row.label.empty()) << row.key;
        EXPECT_FALSE(row.app_label.empty()) << row.key;
        EXPECT_TRUE(static_cast<bool>(row.make)) << row.key;
    }
    for (const char* shipped : {"trajectory", "hand", "spidar-sim", "spidar"}) EXPECT_TRUE(keys.count(shipped));
    DeviceKindInfo taken = *find_device_kind("hand");
    EXPECT_THROW(register_device_kind(taken), std::invalid_argument);
    DeviceKindInfo empty;
    empty.key = "test-no-factory";
    EXPECT_THROW(register_device_kind(empty), std::invalid_argument);
    empty.key = "none";
    empty.make = taken.make;
    EXPECT_THROW(register_device_kind(empty), std::invalid_argument);
}

// ---- the coupling table ----------------------------------------------------------------------

TEST(CouplingTable, EveryKindHasOneRowAndEveryReaderAgrees) {
    const auto& rows = coupling_table();
    ASSERT_EQ(rows.size(), 4u);
    std::set<std::string> keys;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        EXPECT_EQ(static_cast<std::size_t>(rows[i].kind), i) << "rows in the order of CouplingDesc::Kind";
        EXPECT_TRUE(keys.insert(rows[i].key).second);
        EXPECT_EQ(find_coupling(rows[i].key), &rows[i]);
        EXPECT_EQ(coupling_kind_of(rows[i].key), rows[i].kind);
        EXPECT_STREQ(to_string(rows[i].kind), rows[i].key);
        // the scene reader accepts every key
        const std::string path = write_scene(std::string("[coupling]\nkind = \"") + rows[i].key +
                                             "\"\n[device]\nkind = \"hand\"\ntrajectory = \"press\"\n");
        EXPECT_EQ(load_haptic_scene(path).coupling.kind, rows[i].kind) << rows[i].key;
        fs::remove(path);
    }
    EXPECT_TRUE(coupling_info(CouplingDesc::Kind::HapticConstraint).uses_k_c);
    EXPECT_FALSE(coupling_info(CouplingDesc::Kind::Xpbd).uses_k_c);
    try {
        coupling_kind_of("contraint");
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("'contraint'"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("'constraint'"), std::string::npos);
    }
}

TEST(CouplingTable, EachKindAddsWhatItShouldToTheStep) {
    const Model model = build_models(find_scene("paper-box")).at(0);
    CouplingSet set(model);
    CouplingDesc desc;
    ContactMessage free;  // no contact: no kind touches the step
    for (const CouplingKindInfo& row : coupling_table()) {
        StepInput in;
        set.of(row.kind).prepare(model, desc, free, in);
        EXPECT_TRUE(in.external_force_N.empty()) << row.key;
        EXPECT_EQ(in.hook.project, nullptr) << row.key;
    }
    ContactMessage touch;
    touch.contact = true;
    touch.triangle = 0;
    touch.barycentric = Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3);
    touch.force_N = Vec3(0.0, 0.7, 0.0);
    StepInput none, force, constraint, xpbd;
    set.of(CouplingDesc::Kind::None).prepare(model, desc, touch, none);
    set.of(CouplingDesc::Kind::ForceBased).prepare(model, desc, touch, force);
    set.of(CouplingDesc::Kind::HapticConstraint).prepare(model, desc, touch, constraint);
    set.of(CouplingDesc::Kind::Xpbd).prepare(model, desc, touch, xpbd);
    EXPECT_TRUE(none.external_force_N.empty());
    EXPECT_EQ(none.hook.project, nullptr);
    // the force-based coupling: the reaction -F_user, split over the bound particles (Newton's third law)
    ASSERT_EQ(force.external_force_N.size(), static_cast<std::size_t>(model.num_particles()));
    Vec3 sum = Vec3::Zero();
    for (const Vec3& f : force.external_force_N) sum += f;
    EXPECT_NEAR((sum + touch.force_N).norm(), 0.0, 1e-12);
    EXPECT_EQ(force.hook.project, nullptr);
    EXPECT_NE(constraint.hook.project, nullptr);
    EXPECT_NE(xpbd.hook.project, nullptr);
    EXPECT_TRUE(constraint.external_force_N.empty());
}

}  // namespace
}  // namespace oph::haptics
