#include "app/core/compare_view.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "haptics/coupling/coupling.hpp"
#include "haptics/devices/registry/device_registry.hpp"

namespace oph::app {

namespace {

const char* kKeys = "stiffness, iterations (n_s), substeps, k_f, k_c, b_f, proxy_mm, particles, rate_hz";

std::vector<std::string> split(const std::string& s, char by) {
    std::vector<std::string> out(1);
    for (const char c : s) {
        if (c == by) out.emplace_back();
        else if (c != ' ') out.back() += c;
    }
    return out;
}

CompareItem parse_item(const std::string& text, const std::string& spec) {
    const std::string where = "--compare '" + spec + "': ";
    if (text.empty()) throw std::invalid_argument(where + "an empty item (sides are split by ',', items by '+')");
    CompareItem it;
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos) {
        if (!haptics::find_coupling(text))
            throw std::invalid_argument(where + "'" + text + "' is not a coupling (" + haptics::coupling_keys_text() +
                                        ") nor KEY=VALUE (KEY: " + kKeys + ")");
        it.key = text;
        it.is_coupling = true;
        return it;
    }
    it.key = text.substr(0, eq);
    if (it.key == "n_s") it.key = "iterations";
    const std::string value = text.substr(eq + 1);
    char* end = nullptr;
    it.value = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !std::isfinite(it.value))
        throw std::invalid_argument(where + it.key + " = '" + value + "': not a number");
    static const char* known[] = {"stiffness", "iterations", "substeps", "k_f", "k_c", "b_f", "proxy_mm", "particles", "rate_hz"};
    bool ok = false;
    for (const char* k : known) ok |= it.key == k;
    if (!ok) throw std::invalid_argument(where + "unknown key '" + it.key + "' (known: " + kKeys + ")");
    const bool whole = it.key == "iterations" || it.key == "substeps" || it.key == "particles" || it.key == "rate_hz";
    if (whole && (it.value != std::floor(it.value) || it.value < 1.0 || it.value > 1e6))
        throw std::invalid_argument(where + it.key + " = " + value + ": expected a whole number >= 1");
    return it;
}

}  // namespace

std::vector<CompareSide> parse_compare(const std::string& spec) {
    const std::vector<std::string> sides = split(spec, ',');
    if (sides.size() != 2)
        throw std::invalid_argument("--compare '" + spec + "': expected two sides split by one ',' (for example force,constraint)");
    std::vector<CompareSide> out;
    for (const std::string& s : sides) {
        CompareSide side;
        side.label = s;
        for (const std::string& item : split(s, '+')) side.items.push_back(parse_item(item, spec));
        out.push_back(side);
    }
    return out;
}

AppParams apply_side(AppParams p, const CompareSide& side) {
    for (const CompareItem& it : side.items) {
        if (it.is_coupling) p.coupling.kind = haptics::find_coupling(it.key)->kind;
        else if (it.key == "stiffness") p.solver.stiffness = it.value;
        else if (it.key == "iterations") p.solver.iterations = static_cast<int>(it.value);
        else if (it.key == "substeps") p.solver.substeps = static_cast<int>(it.value);
        else if (it.key == "k_f") p.coupling.k_f_N_per_m = it.value;
        else if (it.key == "k_c") p.coupling.k_c = it.value;
        else if (it.key == "b_f") p.coupling.b_f_Ns_per_m = it.value;
        else if (it.key == "proxy_mm") p.coupling.proxy_radius_m = 1e-3 * it.value;
        else if (it.key == "particles") p.particles = static_cast<int>(it.value);
        else if (it.key == "rate_hz") p.solver.dt_s = 1.0 / it.value;
    }
    return p;
}

namespace {

// "" or why the right session cannot share the left's device: one real device cannot drive
// two sessions (two 1 kHz loops commanding one SPIDAR-G6)
std::string device_problem(const AppParams& p) {
    const haptics::DeviceKindInfo* kind = haptics::find_device_kind(p.device);
    if (kind && kind->drive == haptics::DeviceDrive::Hardware)
        return "the compare view needs a simulated device ('" + p.device + "' is real hardware, and one device "
               "cannot drive two sessions): choose a mouse or scripted device";
    return "";
}

}  // namespace

CompareView::CompareView(AppCore& left, const std::string& spec) : left_(left), sides_(parse_compare(spec)), spec_(spec) {
    if (const std::string e = device_problem(left.params()); !e.empty()) throw std::invalid_argument(e);
    right_ = std::make_unique<AppCore>(left.runtime());
    right_->set_measure_timing(left.measure_timing());
    right_->load(apply_side(left.params(), sides_[1]));  // a refusal throws before the left changes
    left_.apply(apply_side(left.params(), sides_[0]));
    left_loads_ = left_.loads();
    right_->mouse_target().set(left_.mouse_target().get());
    right_->set_paused(left_.paused());
}

CompareView::~CompareView() = default;

std::string CompareView::follow() {
    std::string refused = device_problem(left_.params());
    if (refused.empty()) {
        try {
            const long right_loads = right_->loads();
            right_->apply(apply_side(left_.params(), sides_[1]));
            // the left loaded again (a reset, a new scene: at rest): the right too, unless
            // its own change just loaded it
            if (left_.loads() != left_loads_ && right_->loads() == right_loads) right_->reset();
        } catch (const std::exception& e) {
            refused = std::string("compare, right side '") + sides_[1].label + "': " + e.what();
        }
    } else {
        refused = "compare, right side '" + sides_[1].label + "' keeps its device: " + refused;
    }
    left_loads_ = left_.loads();
    if (right_->paused() != left_.paused()) right_->set_paused(left_.paused());
    right_->mouse_target().set(left_.mouse_target().get());  // one grip (a load homes the left's)
    right_->mouse_target().set_orientation(left_.mouse_target().orientation());  // turned as one
    right_->poll();
    return refused;
}

void CompareView::set_target(const Vec3& target_m) {
    left_.mouse_target().set(target_m);
    right_->mouse_target().set(target_m);
}

void CompareView::advance(int physics_steps) {
    left_.advance(physics_steps);
    right_->advance(physics_steps);
}

void CompareView::single_step() {
    if (!left_.paused()) return;  // running: the physics steps by itself
    left_.single_step();
    right_->single_step();
}

}  // namespace oph::app
