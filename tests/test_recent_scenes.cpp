// The window's recent scenes and dropped files (app/shell/recent_scenes.hpp, panel.hpp):
// newest first, each once, at most 8, kept across runs in their file; an unwritable file is
// said, not thrown; a dropped scene file loads through the change path and anything else is
// named and refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "app/core/app_core.hpp"
#include "app/shell/dropped_mesh.hpp"
#include "app/shell/panel.hpp"
#include "app/shell/recent_scenes.hpp"
#include "engine/scenes.hpp"
#include "tests/support/temp_dir.hpp"

namespace oph::app {
namespace {

namespace fs = std::filesystem;

TEST(RecentScenes, NewestFirstEachOnceAtMostEightKeptAcrossRuns) {
    test::TempDir d("recent_scenes");
    const std::string file = (d.path / "sub" / "recent.txt").string();
    {
        RecentScenes r(file);
        EXPECT_TRUE(r.list().empty());
        for (int i = 0; i < 10; ++i) EXPECT_EQ(r.add("scene" + std::to_string(i)), "");
        EXPECT_EQ(r.add("scene5"), "");
        ASSERT_EQ(r.list().size(), RecentScenes::kMax);
        EXPECT_EQ(r.list()[0], "scene5");
        EXPECT_EQ(r.list()[1], "scene9");
        EXPECT_EQ(r.list().back(), "scene2") << "9 to 2 kept, 1 and 0 dropped; 5 moved to the front";
    }
    const RecentScenes again(file);  // the next run
    ASSERT_EQ(again.list().size(), RecentScenes::kMax);
    EXPECT_EQ(again.list()[0], "scene5");
    // a file in a place that cannot be written: said, and the list lives on in memory
    std::ofstream(d.path / "a-file") << "x";
    RecentScenes bad((d.path / "a-file" / "recent.txt").string());
    const std::string e = bad.add("bunny");
    EXPECT_NE(e.find("cannot write"), std::string::npos) << e;
    EXPECT_EQ(bad.list().front(), "bunny");
}

TEST(DroppedFiles, ASceneFileLoadsAndAnythingElseIsNamedAndRefused) {
    test::TempDir d("dropped_scene");
    AppCore core(Runtime::Lockstep);
    core.load(AppCore::defaults_for("bunny"));
    PanelState st;
    st.dropped_dir = d.path.string();
    const std::string box = find_asset_toml("paper-box", "scenes", "scene");
    EXPECT_TRUE(load_dropped(core, st, box));
    EXPECT_EQ(core.params().scene, box);
    EXPECT_TRUE(st.last_error.empty()) << st.last_error;
    EXPECT_FALSE(load_dropped(core, st, "/tmp/notes.txt"));
    EXPECT_NE(st.last_error.find("notes.txt"), std::string::npos) << st.last_error;
    EXPECT_EQ(core.params().scene, box) << "nothing changed";
    EXPECT_FALSE(load_dropped(core, st, "/no/such/scene.toml"));
    EXPECT_NE(st.last_error.find("/no/such/scene.toml"), std::string::npos) << st.last_error;
    EXPECT_EQ(core.params().scene, box);
}

// A mesh dropped on the window loads as a scene of its own (the bunny's settings on it); a
// mesh that is not there is named and nothing changes.
TEST(DroppedFiles, AMeshLoadsAsASceneOfItsOwnAndAMissingOneIsNamed) {
    test::TempDir d("dropped_mesh");
    AppCore core(Runtime::Lockstep);
    core.load(AppCore::defaults_for("paper-box"));
    PanelState st;
    st.dropped_dir = (d.path / "scenes").string();
    const std::string mesh = std::string(OPH_ASSET_DIR) + "/meshes/bunny-458.obj";
    ASSERT_TRUE(load_dropped(core, st, mesh)) << st.last_error;
    EXPECT_EQ(core.params().scene.rfind((d.path / "scenes" / "bunny-458-").string(), 0), 0u) << core.params().scene;
    EXPECT_EQ(core.object().model.num_vertices(), 458);
    EXPECT_EQ(core.object().model.num_particles(), 80);
    EXPECT_NEAR(core.rest_bounds_m().size().y(), 0.08, 1e-9) << "fitted to 8 cm";
    EXPECT_TRUE(is_mesh_file("a/B.PLY"));
    EXPECT_FALSE(is_mesh_file("a/b.toml"));

    const std::string before = core.params().scene;
    EXPECT_FALSE(load_dropped(core, st, (d.path / "gone.stl").string()));
    EXPECT_NE(st.last_error.find("gone.stl"), std::string::npos) << st.last_error;
    EXPECT_EQ(core.params().scene, before) << "nothing changed";
    std::size_t files = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(d.path / "scenes")) ++files;
    EXPECT_EQ(files, 1u) << "nothing written for the missing mesh";
}

}  // namespace
}  // namespace oph::app
