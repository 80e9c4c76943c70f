// `op-haptics-cli demo`, run as a user runs it: end to end into a folder of this process's
// own, its two figures, its JSON, and what the physics must show (the haptic constraint
// holds steadier than the force-based coupling, and both pressed the bunny).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/report/png.hpp"
#include "tests/support/cli_runner.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The demo's folder: per process, so a concurrent run of the suite elsewhere never shares it.
fs::path demo_dir() { return fs::temp_directory_path() / ("oph_test_demo_" + std::to_string(::getpid())); }

// One run of `demo --json` for every test here (it takes a second or two).
struct DemoRun {
    oph::test::CliResult cli;
    json j;
};
const DemoRun& demo_run() {
    static const DemoRun run = [] {
        DemoRun r;
        fs::remove_all(demo_dir());
        r.cli = oph::test::run_cli("demo --json --out " + demo_dir().string());
        if (r.cli.status == 0) r.j = oph::test::json_line(r.cli.out);
        return r;
    }();
    return run;
}

// The folder goes when the process's tests are done.
class RemoveDemoDir : public ::testing::Environment {
public:
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(demo_dir(), ec);
    }
};
[[maybe_unused]] ::testing::Environment* const kRemoveDemoDir = ::testing::AddGlobalTestEnvironment(new RemoveDemoDir);

// Mean brightness (0-255) of the pixels of columns [x0, x1) that are neither the view's
// background nor white (the captions): the surface, as coloured.
double surface_brightness(const oph::report::Image& img, int x0, int x1) {
    double sum = 0.0;
    long n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = x0; x < x1 && x < img.width; ++x) {
            const std::uint8_t* p = &img.rgb[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(x))];
            const bool background = (p[0] == 235 && p[1] == 237 && p[2] == 242) || (p[0] == 255 && p[1] == 255 && p[2] == 255);
            if (background) continue;
            sum += (p[0] + p[1] + p[2]) / 3.0;
            ++n;
        }
    return n ? sum / static_cast<double>(n) : 0.0;
}

TEST(Demo, RunsEndToEndAndWritesBothFigures) {
    const DemoRun& r = demo_run();
    ASSERT_EQ(r.cli.status, 0) << r.cli.out;
    // the table for people (on stderr with --json): a line per coupling
    EXPECT_NE(r.cli.out.find("force-based coupling"), std::string::npos) << r.cli.out;
    EXPECT_NE(r.cli.out.find("haptic constraint"), std::string::npos) << r.cli.out;
    const fs::path demo_png = demo_dir() / "demo.png", forces_png = demo_dir() / "forces.png";
    ASSERT_TRUE(r.j.contains("demo_png") && r.j.contains("forces_png")) << r.j.dump();
    EXPECT_EQ(r.j.at("demo_png").get<std::string>(), demo_png.string());
    EXPECT_EQ(r.j.at("forces_png").get<std::string>(), forces_png.string());
    for (const fs::path& p : {demo_png, forces_png}) {
        ASSERT_TRUE(fs::exists(p)) << p;
        EXPECT_GT(fs::file_size(p), 20000u) << p;  // a drawn figure, not a blank
    }
    // two bunny views with close-ups and a colour bar; a plot
    const oph::report::Image demo = oph::report::read_png(demo_png.string());
    EXPECT_GE(demo.width, 1100);
    EXPECT_GE(demo.height, 700);
    const oph::report::Image forces = oph::report::read_png(forces_png.string());
    EXPECT_GE(forces.width, 800);
    EXPECT_GE(forces.height, 400);
}

TEST(Demo, JsonHasBothCouplingsWithTheirNumbers) {
    const DemoRun& r = demo_run();
    ASSERT_EQ(r.cli.status, 0) << r.cli.out;
    EXPECT_EQ(r.j.at("scene"), "bunny");
    EXPECT_DOUBLE_EQ(r.j.at("k_f").get<double>(), 300.0);
    ASSERT_TRUE(r.j.at("couplings").is_object());
    EXPECT_EQ(r.j.at("couplings").size(), 2u);
    for (const char* kind : {"force", "constraint"}) {
        ASSERT_TRUE(r.j.at("couplings").contains(kind)) << r.j.dump();
        const json& c = r.j.at("couplings").at(kind);
        for (const char* key : {"p2p_force_N", "max_force_N", "max_penetration_m", "pop_through", "deform_us", "blend_us",
                                "step_us", "haptic_tick_p50_us", "haptic_tick_p99_us", "frame_time_s",
                                "frame_max_displacement_m"})
            EXPECT_TRUE(c.contains(key) && c.at(key).is_number()) << kind << "." << key << " in " << c.dump();
        EXPECT_GT(c.at("step_us").get<double>(), 0.0);
        EXPECT_LE(c.at("haptic_tick_p50_us").get<double>(), c.at("haptic_tick_p99_us").get<double>());
        // the frame drawn is in the hold (1.5 to 2.5 s)
        EXPECT_GE(c.at("frame_time_s").get<double>(), 1.5);
        EXPECT_LE(c.at("frame_time_s").get<double>(), 2.5);
    }
}

// What the paper shows, on the bunny: the same press, the same k_f, and the haptic
// constraint's force in the hold is steady where the force-based coupling's oscillates.
TEST(Demo, TheHapticConstraintHoldsSteadierAndBothPressedTheBunny) {
    const DemoRun& r = demo_run();
    ASSERT_EQ(r.cli.status, 0) << r.cli.out;
    const json& force = r.j.at("couplings").at("force");
    const json& constraint = r.j.at("couplings").at("constraint");
    EXPECT_LT(constraint.at("p2p_force_N").get<double>(), force.at("p2p_force_N").get<double>());
    // a clear margin, not a tie: on this press 9 mN against 0.43 N
    EXPECT_LT(10.0 * constraint.at("p2p_force_N").get<double>(), force.at("p2p_force_N").get<double>());
    EXPECT_GT(force.at("max_force_N").get<double>(), 0.1);
    EXPECT_GT(constraint.at("max_force_N").get<double>(), 0.1);
    EXPECT_LT(constraint.at("max_penetration_m").get<double>(), 1e-3);
    // the constraint dents the bunny by about a millimetre; the force-based coupling throws it
    EXPECT_GT(constraint.at("frame_max_displacement_m").get<double>(), 2e-4);
    EXPECT_LT(constraint.at("frame_max_displacement_m").get<double>(), 5e-3);
    EXPECT_GT(force.at("frame_max_displacement_m").get<double>(), constraint.at("frame_max_displacement_m").get<double>());
}

// The picture says what the numbers say: on a colour scale that darkens with displacement,
// the force-based bunny (left) is darker than the haptic constraint's (right).
TEST(Demo, TheFigureIsColouredByDisplacement) {
    const DemoRun& r = demo_run();
    ASSERT_EQ(r.cli.status, 0) << r.cli.out;
    const oph::report::Image demo = oph::report::read_png((demo_dir() / "demo.png").string());
    const double left = surface_brightness(demo, 0, 560), right = surface_brightness(demo, 560, 1120);
    EXPECT_GT(right, left + 40.0) << "left " << left << ", right " << right;
}

TEST(Demo, BadInputIsNamedWithItsExitStatus) {
    const oph::test::CliResult unknown = oph::test::run_cli("demo --bogus");
    EXPECT_EQ(unknown.status, 2) << unknown.out;
    EXPECT_NE(unknown.out.find("unknown option '--bogus'"), std::string::npos) << unknown.out;
    // a folder under a plain file cannot be made (whoever runs the test, root included)
    const fs::path file = fs::temp_directory_path() / ("oph_test_demo_file_" + std::to_string(::getpid()));
    std::ofstream(file) << "x\n";
    const fs::path under = file / "out";
    const oph::test::CliResult bad = oph::test::run_cli("demo --out " + under.string());
    EXPECT_EQ(bad.status, 2) << bad.out;
    EXPECT_NE(bad.out.find("--out " + under.string()), std::string::npos) << bad.out;
    EXPECT_FALSE(fs::exists(under));
    const oph::test::CliResult plain = oph::test::run_cli("demo --out " + file.string());
    EXPECT_EQ(plain.status, 2) << plain.out;
    EXPECT_NE(plain.out.find("not a directory"), std::string::npos) << plain.out;
    fs::remove(file);
}

}  // namespace
