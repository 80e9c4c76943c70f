// The hard-case catalogue: one table of cases that must hold whatever the user, the device or
// the scene does (device faults, parameter extremes, odd geometry, a million ticks). Each row
// runs one scenario and measures one invariant: the worst value seen over the run, against a
// limit stated with the row (a physical or analytic bound, never a number fitted to today's
// output). The tests run every row (tests/test_hard_case_catalogue.cpp); `op-haptics-cli
// hardcases` prints the table (docs/hardcases.md).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace oph::hardcases {

/// Which side of the limit passes.
enum class Sense { AtMost, AtLeast };

/// What a row's run found: the worst value of its invariant and the run that gave it.
struct Measured {
    double worst = 0.0;
    std::string where;  ///< which run of the row gave the worst value ("bunny/xpbd")
};

struct HardCase {
    std::string name;       ///< the case ("NaN reading, 10 ticks mid-press")
    std::string invariant;  ///< the invariant's name ("force bounded")
    std::string unit;       ///< the worst value's unit ("N", "ms", "" for a count)
    double limit = 0.0;
    Sense sense = Sense::AtMost;
    std::string limit_why;  ///< where the limit comes from ("the 20 N clamp")
    std::function<Measured()> run;
};

/// The catalogue, in priority order (device faults, parameter extremes, geometry, drift).
const std::vector<HardCase>& catalogue();

/// A row's result: its measurement, whether it passed, and how long it took (s, wall).
struct Result {
    const HardCase* row = nullptr;
    Measured measured;
    bool pass = false;
    double seconds = 0.0;
};

/// Whether `worst` passes `row` (a value that is not finite never passes).
bool passes(const HardCase& row, double worst);

/// Runs one row. Runs shared by several rows are computed once per process.
Result run_case(const HardCase& row);

}  // namespace oph::hardcases
