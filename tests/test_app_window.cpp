// The window code path of op-haptics: with no display it says so and points to the snapshot
// command; under Xvfb (when installed) it opens the GL 3.3 core window, runs the threaded
// simulation and the panel for some frames and draws the bunny.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "app/report/png.hpp"

namespace {

namespace fs = std::filesystem;

// built by appending (GCC 12 warns falsely on "literal" + std::to_string(...))
std::string with_number(const char* prefix, int n, const char* suffix = "") {
    std::string s(prefix);
    s += std::to_string(n);
    s += suffix;
    return s;
}

int run(const std::string& cmd, std::string* output = nullptr) {
    const fs::path log = fs::temp_directory_path() / with_number("oph_app_window_", ::getpid(), ".log");
    const int s = std::system((cmd + " > " + log.string() + " 2>&1").c_str());
    if (output) {
        std::ifstream in(log);
        std::stringstream ss;
        ss << in.rdbuf();
        *output = ss.str();
    }
    fs::remove(log);
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
}

std::string find_xvfb() {
    for (const char* p : {"/usr/bin/Xvfb", "/usr/local/bin/Xvfb", "/bin/Xvfb"})
        if (fs::exists(p)) return p;
    return "";
}

TEST(AppWindow, WithoutADisplayItPointsToTheSnapshotCommandAndFails) {
    std::string out;
    const int rc = run("env -u DISPLAY -u WAYLAND_DISPLAY " + std::string(OPH_GUI_PATH) + " --frames 1", &out);
    EXPECT_EQ(rc, 2) << out;
    EXPECT_NE(out.find("no display"), std::string::npos) << out;
    EXPECT_NE(out.find("op-haptics-cli snapshot"), std::string::npos) << out;
    EXPECT_NE(out.find("Xvfb"), std::string::npos) << out;
}

TEST(AppWindow, BadOptionsAndScenesAreNamed) {
    std::string out;
    EXPECT_EQ(run(std::string(OPH_GUI_PATH) + " --frames zero", &out), 2);
    EXPECT_NE(out.find("--frames"), std::string::npos) << out;
    EXPECT_EQ(run("DISPLAY=:9999 " + std::string(OPH_GUI_PATH) + " --scene no-such-scene --frames 1", &out), 1);
    EXPECT_NE(out.find("no-such-scene"), std::string::npos) << out;
    EXPECT_EQ(run("DISPLAY=:9999 " + std::string(OPH_GUI_PATH) + " --compare force,springy --frames 1", &out), 2);
    EXPECT_NE(out.find("'springy'"), std::string::npos) << out;
    EXPECT_EQ(run(std::string(OPH_GUI_PATH) + " --ui-scale 9 --frames 1", &out), 2);
    EXPECT_NE(out.find("--ui-scale"), std::string::npos) << out;
}

// Starts Xvfb on a free display number; stops it (by its own pid) on destruction.
class Xvfb {
public:
    explicit Xvfb(const std::string& binary) {
        // from a number of this process's own, so two window tests run side by side (ctest -j)
        // do not both take the first free display before either server has made its socket
        const int first = 91 + static_cast<int>(::getpid() % 60) * 3;
        for (int n = first; n < first + 30 && display_.empty(); ++n) {
            if (fs::exists(with_number("/tmp/.X11-unix/X", n)) || fs::exists(with_number("/tmp/.X", n, "-lock")))
                continue;
            const pid_t pid = ::fork();
            if (pid == 0) {
                const std::string d = with_number(":", n);
                std::freopen("/dev/null", "w", stderr);
                std::freopen("/dev/null", "w", stdout);
                ::execl(binary.c_str(), binary.c_str(), d.c_str(), "-screen", "0", "1024x768x24", "-nolisten", "tcp",
                        static_cast<char*>(nullptr));
                ::_exit(127);
            }
            for (int k = 0; k < 100; ++k) {  // up to 10 s for the socket
                if (fs::exists(with_number("/tmp/.X11-unix/X", n))) {
                    pid_ = pid;
                    display_ = with_number(":", n);
                    break;
                }
                int status = 0;
                if (::waitpid(pid, &status, WNOHANG) == pid) break;  // it exited: try the next number
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            }
            if (display_.empty()) {
                ::kill(pid, SIGTERM);
                ::waitpid(pid, nullptr, 0);
            }
        }
    }
    ~Xvfb() {
        if (pid_ > 0) {
            ::kill(pid_, SIGTERM);
            ::waitpid(pid_, nullptr, 0);
        }
    }
    const std::string& display() const { return display_; }

private:
    pid_t pid_ = -1;
    std::string display_;
};

TEST(AppWindow, UnderXvfbTheWindowRunsAndDrawsTheBunnyAndThePanel) {
    const std::string xvfb = find_xvfb();
    if (xvfb.empty()) GTEST_SKIP() << "Xvfb is not installed (apt-get install xvfb; setup.sh installs it): "
                                      "the window path is not tested here";
    Xvfb server(xvfb);
    ASSERT_FALSE(server.display().empty()) << "Xvfb did not start";
    const fs::path shot = fs::temp_directory_path() / with_number("oph_window_", ::getpid(), ".png");
    std::string out;
    const int rc = run("DISPLAY=" + server.display() + " " + std::string(OPH_GUI_PATH) +
                           " --size 800x600 --frames 90 --screenshot " + shot.string(),
                       &out);
    ASSERT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("physics steps"), std::string::npos) << out;
    const oph::report::Image img = oph::report::read_png(shot.string());
    fs::remove(shot);
    ASSERT_EQ(img.width, 800);
    ASSERT_EQ(img.height, 600);
    // the bunny's colour (0.86, 0.62, 0.45 shaded: red clearly above blue) right of the panel,
    // and the panel's light widgets at the left
    long bunny = 0, panel = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const std::uint8_t* p = &img.rgb[3 * (static_cast<std::size_t>(y) * 800 + static_cast<std::size_t>(x))];
            if (x > 380 && p[0] > p[2] + 40) ++bunny;
            if (x < 340 && p[2] > p[0] + 30) ++panel;  // the panel's blue headers and sliders
        }
    EXPECT_GT(bunny, 4000) << "no bunny in the window";
    EXPECT_GT(panel, 1000) << "no panel in the window";
}


// The compare view's window: two bunnies side by side, each its own threaded session (both
// report their haptic loops), and the shared plots along the bottom; at --ui-scale 2 the
// panel is twice as wide.
TEST(AppWindow, UnderXvfbTheCompareViewDrawsTwoSessionsAndTheUiScales) {
    const std::string xvfb = find_xvfb();
    if (xvfb.empty()) GTEST_SKIP() << "Xvfb is not installed: the window path is not tested here";
    Xvfb server(xvfb);
    ASSERT_FALSE(server.display().empty()) << "Xvfb did not start";
    const fs::path shot = fs::temp_directory_path() / with_number("oph_compare_", ::getpid(), ".png");
    std::string out;
    const int rc = run("DISPLAY=" + server.display() + " " + std::string(OPH_GUI_PATH) +
                           " --compare force,constraint --size 1000x700 --frames 60 --screenshot " + shot.string(),
                       &out);
    ASSERT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("compare force | constraint: right session"), std::string::npos) << out;
    const oph::report::Image img = oph::report::read_png(shot.string());
    ASSERT_EQ(img.width, 1000);
    long left = 0, right = 0, plot_white = 0;
    const int view_x = 380, half = view_x + (1000 - view_x) / 2;
    for (int y = 0; y < img.height; ++y)
        for (int x = view_x; x < img.width; ++x) {
            const std::uint8_t* p = &img.rgb[3 * (static_cast<std::size_t>(y) * 1000 + static_cast<std::size_t>(x))];
            if (p[0] > p[2] + 40) ++(x < half ? left : right);
            if (y > 700 - 240 && p[0] == 255 && p[1] == 255 && p[2] == 255) ++plot_white;
        }
    EXPECT_GT(left, 3000) << "no bunny on the left";
    EXPECT_GT(right, 3000) << "no bunny on the right";
    EXPECT_GT(plot_white, 30000) << "no plots along the bottom";

    ASSERT_EQ(run("DISPLAY=" + server.display() + " " + std::string(OPH_GUI_PATH) +
                      " --ui-scale 2 --size 1000x700 --frames 20 --screenshot " + shot.string(),
                  &out),
              0)
        << out;
    const oph::report::Image big = oph::report::read_png(shot.string());
    fs::remove(shot);
    long panel_beyond_380 = 0;  // the panel's light grey background at x in (400, 700)
    for (int y = 100; y < 600; ++y)
        for (int x = 400; x < 700; ++x) {
            const std::uint8_t* p = &big.rgb[3 * (static_cast<std::size_t>(y) * 1000 + static_cast<std::size_t>(x))];
            if (p[0] == p[1] && p[1] == p[2] && p[0] >= 235 && p[0] <= 245) ++panel_beyond_380;
        }
    EXPECT_GT(panel_beyond_380, 80000) << "the panel is 760 px wide at scale 2 (at 1: about 22,000, the plot strip)";
}

// The study mode's window: --start opens (or resumes) the session with the whole plan on
// disk, shows the experimenter panel and the participant's prompt, and a saved session of
// another version of the protocol is refused, naming the field, never overwritten.
TEST(AppWindow, UnderXvfbTheStudyModeStartsASessionAndRefusesAnotherPlansSession) {
    const std::string xvfb = find_xvfb();
    if (xvfb.empty()) GTEST_SKIP() << "Xvfb is not installed (apt-get install xvfb; setup.sh installs it)";
    Xvfb server(xvfb);
    ASSERT_FALSE(server.display().empty()) << "Xvfb did not start";
    const fs::path dir = fs::temp_directory_path() / with_number("oph_window_study_", ::getpid());
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string protocol = std::string(OPH_ASSET_DIR) + "/protocols/stiffness-jnd.toml";
    const fs::path shot = dir / "study.png";
    const std::string gui = "DISPLAY=" + server.display() + " " + std::string(OPH_GUI_PATH);
    std::string out;
    const int rc = run(gui + " --study " + protocol + " --out " + (dir / "data").string() +
                           " --participant P07 --experimenter ED --start --frames 40 --screenshot " + shot.string(),
                       &out);
    ASSERT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("study stiffness-jnd, participant P07, session 1: ready, 0 of 178 trials saved"), std::string::npos)
        << out;
    const fs::path ses = dir / "data" / "stiffness-jnd" / "sub-P07" / "ses-1";
    std::ifstream in(ses / "session.json");
    std::stringstream json;
    json << in.rdbuf();
    EXPECT_NE(json.str().find("\"planned_trials\": 178"), std::string::npos);
    EXPECT_NE(json.str().find("\"experimenter\": \"ED\""), std::string::npos);
    EXPECT_NE(json.str().find("\"device\": \"spidar-sim\""), std::string::npos);
    const oph::report::Image img = oph::report::read_png(shot.string());
    ASSERT_EQ(img.width, 1280);
    // the prompt's box right of the experimenter panel: dark text on a light box near the top
    long dark = 0;
    for (int y = 20; y < 80; ++y)
        for (int x = 500; x < 1200; ++x) {
            const std::uint8_t* p = &img.rgb[3 * (static_cast<std::size_t>(y) * 1280 + static_cast<std::size_t>(x))];
            if (p[0] < 80 && p[1] < 80 && p[2] < 80) ++dark;
        }
    EXPECT_GT(dark, 300) << "no prompt in the participant's view";
    // the same study id from a changed protocol file: its plan's hash differs, so the saved
    // session is refused and left as it was
    const fs::path changed = dir / "stiffness-jnd.toml";
    fs::copy_file(protocol, changed);
    std::ofstream(changed, std::ios::app) << "\n# a changed copy\n";
    const int refused = run(gui + " --study " + changed.string() + " --out " + (dir / "data").string() +
                                " --participant P07 --start --frames 5",
                            &out);
    EXPECT_EQ(refused, 1) << out;
    EXPECT_NE(out.find("cannot start"), std::string::npos) << out;
    std::ifstream again(ses / "session.json");
    std::stringstream json2;
    json2 << again.rdbuf();
    EXPECT_EQ(json2.str(), json.str()) << "never overwritten";
    fs::remove_all(dir);
}

}  // namespace
