// Lessons (issue 15): short guided tours for teaching, as data files (assets/lessons/*.toml,
// docs/lessons.md), not code. Each step sets up a scene and settings, and says what to try
// and what to notice; the panel's Lessons section walks through them. A step starts from its
// scene's own settings and changes only the keys it gives, so a step is the same whatever
// came before it. Every error is "FILE:LINE: KEY = VALUE: what was expected".
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "app/core/app_core.hpp"

namespace oph::app {

struct LessonStep {
    std::string title;
    std::string scene = "bunny";              ///< a shipped scene name or a .toml path
    std::optional<std::string> coupling;      ///< "force", "constraint", "xpbd"
    std::optional<double> k_f_N_per_m, k_c, b_f_Ns_per_m;
    std::optional<double> stiffness;
    std::optional<int> iterations, substeps;
    std::string try_text;                     ///< what to do
    std::string notice;                       ///< what to look and feel for
};

struct Lesson {
    std::string path;
    std::string title;
    std::string summary;
    std::vector<LessonStep> steps;
};

/// Reads a lesson file; SceneError naming the file, line and key.
Lesson load_lesson(const std::string& path);
/// The same for text in memory; `path` names it and locates a relative scene.
Lesson load_lesson_text(std::string_view text, const std::string& path);
/// The shipped lessons (assets/lessons/*.toml), in file-name order.
std::vector<Lesson> shipped_lessons();

/// The app's parameters for `step`: its scene's defaults with the step's keys, the device and
/// press options kept from `current`. Validated by the caller's AppCore::apply/load.
AppParams params_for_step(const LessonStep& step, const AppParams& current);

}  // namespace oph::app
