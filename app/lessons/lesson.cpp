#include "app/lessons/lesson.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>

#include "engine/scene_reader.hpp"
#include "engine/scenes.hpp"
#include "haptics/coupling/coupling.hpp"

namespace oph::app {
namespace {

LessonStep read_step(TableReader& r) {
    LessonStep s;
    s.title = r.string("title").value_or("");
    if (s.title.empty()) r.fail("title", "every step needs a title");
    s.scene = r.string("scene").value_or("bunny");
    if (const auto c = r.string("coupling")) {
        if (*c != "force" && *c != "constraint" && *c != "xpbd") r.fail("coupling", "expected force, constraint or xpbd");
        s.coupling = *c;
    }
    if (const auto v = r.number("k_f")) s.k_f_N_per_m = r.require_range("k_f", *v, 1.0, 1e5);
    if (const auto v = r.number("k_c")) s.k_c = r.require_range("k_c", *v, 0.0, 1.0, true);
    if (const auto v = r.number("b_f")) s.b_f_Ns_per_m = r.require_range("b_f", *v, 0.0, 1000.0);
    if (const auto v = r.number("stiffness")) s.stiffness = r.require_range("stiffness", *v, 0.0, 1.0);
    if (const auto v = r.integer("iterations")) s.iterations = static_cast<int>(r.require_range("iterations", *v, 1LL, 1000LL));
    if (const auto v = r.integer("substeps")) s.substeps = static_cast<int>(r.require_range("substeps", *v, 1LL, 1000LL));
    s.try_text = r.string("try").value_or("");
    s.notice = r.string("notice").value_or("");
    if (s.try_text.empty()) r.fail("try", "every step says what to try");
    if (s.notice.empty()) r.fail("notice", "every step says what to notice");
    r.finish();
    return s;
}

}  // namespace

Lesson load_lesson_text(std::string_view text, const std::string& path) {
    const toml::table doc = parse_toml_text(text, path);
    TableReader root(doc, "", path);
    Lesson l;
    l.path = path;
    const toml::table* head = root.table("lesson");
    if (!head) root.fail("lesson", "a lesson needs a [lesson] table");
    TableReader h(*head, "lesson", path);
    l.title = h.string("title").value_or("");
    if (l.title.empty()) h.fail("title", "a lesson needs a title");
    l.summary = h.string("summary").value_or("");
    h.finish();
    const std::vector<const toml::table*> steps = root.tables("step");
    if (steps.empty()) root.fail("step", "a lesson needs at least one [[step]]");
    for (std::size_t k = 0; k < steps.size(); ++k) {
        TableReader sr(*steps[k], "step[" + std::to_string(k) + "]", path);
        l.steps.push_back(read_step(sr));
        LessonStep& s = l.steps.back();
        if (s.scene.find(".toml") != std::string::npos && std::filesystem::path(s.scene).is_relative())
            s.scene = (std::filesystem::path(path).parent_path() / s.scene).lexically_normal().string();
    }
    root.finish();
    return l;
}

Lesson load_lesson(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError("cannot read lesson '" + path + "'");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return load_lesson_text(text, path);
}

std::vector<Lesson> shipped_lessons() {
    std::vector<Lesson> out;
    for (const std::string& name : asset_toml_names("lessons"))
        out.push_back(load_lesson(find_asset_toml(name, "lessons", "lesson")));
    return out;
}

AppParams params_for_step(const LessonStep& step, const AppParams& current) {
    AppParams p = with_device_of(AppCore::defaults_for(step.scene), current);
    if (step.coupling) p.coupling.kind = haptics::coupling_kind_of(*step.coupling);
    if (step.k_f_N_per_m) p.coupling.k_f_N_per_m = *step.k_f_N_per_m;
    if (step.k_c) p.coupling.k_c = *step.k_c;
    if (step.b_f_Ns_per_m) p.coupling.b_f_Ns_per_m = *step.b_f_Ns_per_m;
    if (step.stiffness) p.solver.stiffness = *step.stiffness;
    if (step.iterations) p.solver.iterations = *step.iterations;
    if (step.substeps) p.solver.substeps = *step.substeps;
    return p;
}

}  // namespace oph::app
