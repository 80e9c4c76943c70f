// Lessons as data (app/lessons/lesson.hpp): at least four ship, each step's settings reach the
// running core through the panel's one change path, a step starts from its scene's own
// settings whatever came before, and a malformed file is named by file, line and key.
#include <gtest/gtest.h>

#include <string>

#include "app/core/app_core.hpp"
#include "app/lessons/lesson.hpp"
#include "engine/scenes.hpp"

namespace oph::app {
namespace {

TEST(Lessons, FourShipAndEveryStepAppliesToTheRunningCore) {
    const std::vector<Lesson> lessons = shipped_lessons();
    ASSERT_GE(lessons.size(), 4u);
    AppCore core(Runtime::Lockstep);
    core.load(AppCore::defaults_for("bunny"));
    for (const Lesson& l : lessons) {
        EXPECT_FALSE(l.title.empty()) << l.path;
        ASSERT_FALSE(l.steps.empty()) << l.path;
        for (const LessonStep& s : l.steps) {
            SCOPED_TRACE(l.path + ": " + s.title);
            EXPECT_NO_THROW(core.apply(params_for_step(s, core.params())));
            core.advance(2);
            const AppParams& p = core.params();
            EXPECT_EQ(p.coupling.kind, haptics::coupling_kind_of(s.coupling.value_or(to_string(p.coupling.kind))));
            EXPECT_EQ(p.coupling.k_f_N_per_m, s.k_f_N_per_m.value_or(p.coupling.k_f_N_per_m));
            EXPECT_EQ(p.coupling.k_c, s.k_c.value_or(p.coupling.k_c));
            EXPECT_EQ(p.solver.stiffness, s.stiffness.value_or(p.solver.stiffness));
            EXPECT_EQ(p.solver.iterations, s.iterations.value_or(p.solver.iterations));
            EXPECT_FALSE(s.try_text.empty());
            EXPECT_FALSE(s.notice.empty());
        }
    }
}

TEST(Lessons, AStepStartsFromItsScenesOwnSettings) {
    const AppParams bunny = AppCore::defaults_for("bunny");
    LessonStep soft;
    soft.stiffness = 0.1;
    soft.iterations = 40;
    AppParams current = params_for_step(soft, bunny);
    current.device = "hand";
    LessonStep plain;  // gives no key: the scene's own values, not the last step's
    const AppParams p = params_for_step(plain, current);
    EXPECT_EQ(p.solver.stiffness, bunny.solver.stiffness);
    EXPECT_EQ(p.solver.iterations, bunny.solver.iterations);
    EXPECT_EQ(p.device, "hand") << "the device is the user's, kept";
}

TEST(Lessons, AMalformedLessonIsNamedByFileLineAndKey) {
    const std::string good = R"([lesson]
title = "t"

[[step]]
title = "s"
coupling = "constraint"
try = "press"
notice = "look"
)";
    auto error_of = [](const std::string& text) {
        try {
            load_lesson_text(text, "l.toml");
        } catch (const std::exception& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(error_of(good), "no error");
    auto with = [&](const std::string& from, const std::string& to) {
        std::string t = good;
        t.replace(t.find(from), from.size(), to);
        return t;
    };
    EXPECT_NE(error_of(with("coupling = \"constraint\"", "coupling = \"spring\"")).find("l.toml:6: step[0].coupling"),
              std::string::npos)
        << error_of(with("coupling = \"constraint\"", "coupling = \"spring\""));
    EXPECT_NE(error_of(with("try = \"press\"\n", "")).find("what to try"), std::string::npos);
    EXPECT_NE(error_of(with("notice = \"look\"", "notice = \"look\"\nk_c = 2")).find("step[0].k_c"), std::string::npos);
    EXPECT_NE(error_of(with("notice = \"look\"", "notice = \"look\"\nstifness = 0.3")).find("stifness"), std::string::npos);
    EXPECT_NE(error_of("[lesson]\ntitle = \"t\"\n").find("at least one [[step]]"), std::string::npos);
}

}  // namespace
}  // namespace oph::app
