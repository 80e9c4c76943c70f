// The paper's tests 1 and 2 (method.md section 6) as one unit, and what they show: which of
// the paper's results a scene reproduces, each judged by a rule written down here (the
// experiment's summary says the same words).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "app/experiment/paper_experiment.hpp"

namespace oph::haptics {

/// The stiffnesses of test 2 (k_f = 300 N/m, k_c = 0.225).
inline constexpr std::array<double, 3> kPaperStiffness{0.5, 0.4, 0.3};

struct PaperTests {
    std::array<PressRun, 3> test1_force, test1_constraint;  ///< at kPaperKf, stiffness 0.5
    std::array<PressRun, 3> test2_force, test2_constraint;  ///< at kPaperStiffness, k_f 300
};

/// Test 1 with the published pairs and test 2, on `scene` (its device: scripted or a hand).
PaperTests run_paper_tests(const HapticScene& scene, const PressSpec& base = {});

/// What reproduces.
struct PaperVerdict {
    double max_k_c_error = 0.0;          ///< max |k_c - k_c paper| / k_c paper over the three
    bool identification = false;         ///< every pair matched (not saturated) within 10 %
    bool test1_force_grows = false;      ///< force-based p2p 100 < 200 < 300, none diverged
    bool test1_constraint_steady = false;///< every test-1 constraint press stable
    bool test2_force_grows = false;      ///< force-based p2p 0.5 < 0.4 < 0.3, none diverged
    bool test2_constraint_steady = false;
    int force_diverged = 0;              ///< force-based presses that diverged (of 6)
    /// force-based p2p / constraint p2p at k_f = 300 N/m (test 1's last) and at k = 0.3
    /// (test 2's last); 0 where the force-based press diverged
    double test1_ratio = 0.0, test2_ratio = 0.0;
    bool all() const {
        return identification && test1_force_grows && test1_constraint_steady && test2_force_grows &&
               test2_constraint_steady;
    }
};
inline constexpr double kPairTolerance = 0.10;

PaperVerdict judge(const std::vector<Identification>& ids, const PaperTests& tests);

/// The verdict in Markdown bullets, each with the numbers behind it.
std::string verdict_markdown(const PaperVerdict& v, const std::vector<Identification>& ids, const PaperTests& tests);

}  // namespace oph::haptics
