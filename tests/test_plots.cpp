// The live plots with axes (app/core/plots.hpp, app/shell/axis_plot.hpp, plot_strip.hpp):
// each series keeps its own times in a ring, oldest first, and starts again when time goes
// back (a new session); the value axis covers what the
// window shows (stacked lines by their sums); a pause or "freeze" holds a copy while the
// live plots go on; the panel, every section open, still fits a 1280x800 window.
#include <gtest/gtest.h>

#include <imgui.h>
#include <imgui_internal.h>

#include "app/shell/axis_plot.hpp"
#include "app/shell/panel.hpp"
#include "app/shell/plot_strip.hpp"
#include "tests/support/bunny_press.hpp"

namespace oph::app {
namespace {

TEST(Plots, ASeriesKeepsItsTimesOldestFirstInARing) {
    Series s;
    for (int i = 0; i < Series::kCapacity + 10; ++i) s.push(0.01 * i, static_cast<float>(i));
    ASSERT_EQ(s.count(), Series::kCapacity);
    EXPECT_EQ(s.value(0), 10.0f) << "the 10 oldest dropped";
    EXPECT_DOUBLE_EQ(s.time(0), 0.10);
    EXPECT_EQ(s.latest(), static_cast<float>(Series::kCapacity + 9));
    EXPECT_EQ(s.first_at_or_after(0.105), 1);
    EXPECT_EQ(s.first_at_or_after(-1.0), 0);
    EXPECT_EQ(s.first_at_or_after(1e9), s.count());
    EXPECT_EQ(s.min(), 10.0f);
    s.push(0.0, -5.0f);  // time went back: a new session, the series starts again
    EXPECT_EQ(s.count(), 1);
    EXPECT_EQ(s.latest(), -5.0f);
}

TEST(Plots, TheValueAxisCoversTheWindowAndStackedLinesBySum) {
    Series a, b;
    for (int i = 0; i <= 100; ++i) {
        a.push(0.1 * i, i < 50 ? 100.0f : 2.0f);  // 100 only before t = 5 s
        b.push(0.1 * i, 3.0f);
    }
    double lo = 0.0, hi = 0.0;
    plot_value_range({{&a, "a"}, {&b, "b"}}, 6.0, 10.0, false, lo, hi);
    EXPECT_LT(lo, 2.0);
    EXPECT_GT(hi, 3.0);
    EXPECT_LT(hi, 3.1) << "the 100s before the window are not in it";
    plot_value_range({{&a, "a", 0, true}, {&b, "b", 0, true}}, 6.0, 10.0, true, lo, hi);
    EXPECT_DOUBLE_EQ(lo, 0.0);
    EXPECT_GT(hi, 5.0) << "2 + 3 stacked";
    EXPECT_LT(hi, 5.3);
}

TEST(Plots, AFreezeOrAPauseHoldsACopyWhileTheLivePlotsGoOn) {
    AppCore core(Runtime::Lockstep);
    core.set_measure_timing(false);
    core.load(test::bunny_press());
    core.advance(50);
    PlotStripState st;
    double end_s = 0.0;
    const Plots& held = plots_to_show(core, st, 0, true, end_s);
    const int n = held.force_N.count();
    EXPECT_DOUBLE_EQ(end_s, core.time_s());
    core.advance(50);
    double end2 = 0.0;
    const Plots& still = plots_to_show(core, st, 0, true, end2);
    EXPECT_EQ(&still, &held);
    EXPECT_EQ(still.force_N.count(), n) << "held as it was";
    EXPECT_DOUBLE_EQ(end2, end_s);
    EXPECT_GT(core.plots().force_N.count(), n) << "the live plots went on";
    const Plots& live = plots_to_show(core, st, 0, false, end2);
    EXPECT_EQ(&live, &core.plots());
    EXPECT_FALSE(st.held[0]) << "released";
}

// a headless ImGui frame of the panel at 1280x800 with every header open
TEST(Plots, ThePanelWithEverySectionOpenFits1280x800) {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = ImVec2(1280.0f, 800.0f);
    io.DeltaTime = 1.0f / 60.0f;
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);  // the font atlas, as a backend would build it
    AppCore core(Runtime::Lockstep);
    core.load(test::bunny_press());
    core.advance(20);
    core.measure_accuracy();
    PanelState st;
    st.scenes = shipped_scene_names();
    st.lessons = shipped_lessons();
    // the panel's height after a few frames: as it opens, or with every header forced open
    const auto height_px = [&](bool open_all) {
        float content = 0.0f;
        for (int frame = 0; frame < 3; ++frame) {
            ImGui::NewFrame();
            for (const char* header : {"Lessons", "Scene", "Device", "Coupling", "Model", "View", "Compare", "Plots"}) {
                ImGuiWindow* win = ImGui::FindWindowByName("op-haptics");
                if (win && open_all) win->StateStorage.SetInt(win->GetID(header), 1);
            }
            draw_panel(core, st);
            ImGui::Render();
            if (ImGuiWindow* win = ImGui::FindWindowByName("op-haptics"))
                content = win->ContentSize.y + win->TitleBarHeight() + 2.0f * ImGui::GetStyle().WindowPadding.y;
        }
        return content;
    };
    const float as_opened = height_px(false);
    const float content = height_px(true);
    ImGui::DestroyContext();
    EXPECT_GT(content, 400.0f) << "every section drawn";
    EXPECT_GT(content, as_opened + 50.0f) << "the closed headers (Lessons, Compare) were opened: " << as_opened << " px closed";
    EXPECT_LE(content, 800.0f) << "the panel scrolls at 1280x800";
}

}  // namespace
}  // namespace oph::app
