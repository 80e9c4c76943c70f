// The compare view's two sessions (no GL, no ImGui): the same scene and input through two
// settings, each with its own 1 kHz loop and physics (two AppCores), so a class sees and
// feels what one setting changes: the force-based coupling against the haptic constraint
// (the paper's point), stiffness 0.5 against 0.3, n_s 2 against 20.
//
// A spec is two sides split by a comma; a side is items joined by '+': a coupling key
// (none, force, constraint, xpbd) or KEY=VALUE with KEY one of stiffness, iterations (or
// n_s), substeps, k_f (N/m), k_c, b_f (N s/m), proxy_mm, particles, rate_hz.
//   force,constraint        stiffness=0.5,stiffness=0.3       force+k_f=1000,constraint+k_f=1000
//
// The left session is the caller's core (the one the panel edits), given the left side's
// items when the view opens; the right one is a core of its own whose settings are always
// the left's with the right side's items on top (follow(), once a frame). Both read one
// grip target, and pause, single steps and resets reach both.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "app/core/app_core.hpp"

namespace oph::app {

/// One item of a side: a coupling key (value empty) or KEY=VALUE.
struct CompareItem {
    std::string key;
    double value = 0.0;
    bool is_coupling = false;
};
struct CompareSide {
    std::string label;  ///< the side as written ("force", "stiffness=0.3")
    std::vector<CompareItem> items;
};

/// The two sides of `spec`; std::invalid_argument naming the item and what is wrong.
std::vector<CompareSide> parse_compare(const std::string& spec);
/// `base` with `side`'s items applied (SI units; proxy_mm in mm, rate_hz in Hz).
AppParams apply_side(AppParams base, const CompareSide& side);

class CompareView {
public:
    /// Opens the view on `left` (it gets the left side's items; kept by reference, must
    /// outlive the view) and builds the right session. Throws std::invalid_argument (a bad
    /// spec, or a real device: one device cannot drive two sessions) or what AppCore::load
    /// throws (a setting the model refuses); `left` then keeps its settings.
    CompareView(AppCore& left, const std::string& spec);
    ~CompareView();
    CompareView(const CompareView&) = delete;
    CompareView& operator=(const CompareView&) = delete;

    /// Once a frame, after the left core's changes: the right session takes the left's
    /// settings with its own items (never a real device: it keeps its own and says so), its
    /// pause state, its loads (a reset, a new scene) and its grip target; then it is polled
    /// (threaded). Returns the right core's refusal of a change ("" when none).
    std::string follow();
    /// The grip target, to both sessions at once.
    void set_target(const Vec3& target_m);
    /// Lockstep: both sessions, `physics_steps` steps.
    void advance(int physics_steps);
    /// One physics step of both while paused (nothing while running).
    void single_step();

    AppCore& left() { return left_; }
    AppCore& right() { return *right_; }
    const AppCore& left() const { return left_; }
    const AppCore& right() const { return *right_; }
    const std::string& left_label() const { return sides_[0].label; }
    const std::string& right_label() const { return sides_[1].label; }
    const std::string& spec() const { return spec_; }

private:
    AppCore& left_;
    std::unique_ptr<AppCore> right_;
    std::vector<CompareSide> sides_;
    std::string spec_;
    long left_loads_ = 0;
};

}  // namespace oph::app
