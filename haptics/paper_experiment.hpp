// The paper's evaluation (method.md section 6), headless: presses of the paper box with
// the force-based coupling and with the haptic constraint, the identification of k_c
// against k_f, and the two stability tests. Plots and files are the CLI's business.
#pragma once

#include <string>
#include <vector>

#include "haptics/metrics.hpp"
#include "haptics/trajectory_device.hpp"

namespace oph::haptics {

struct PressSpec {
    CouplingDesc::Kind coupling = CouplingDesc::Kind::HapticConstraint;
    double k_f_N_per_m = 300.0;
    double k_c = 0.225;
    double stiffness = 0.5;        ///< the box's shape-matching k
    double depth_m = 0.005;        ///< device depth below the top at the bottom of the press
    PressTiming timing;
};

struct PressRun {
    PressSpec spec;
    std::vector<TickRecord> records;  ///< every haptic tick
    RunMetrics metrics;
    double surface_depth_m = 0.0;     ///< how far the touched surface went down in the hold
    double hold_start_s = 0.0, hold_end_s = 0.0;
};

/// One press of `scene`'s first object (the paper box) with the device playing the press.
PressRun run_press(const Scene& scene, const PressSpec& spec);

struct Identification {
    double k_f_N_per_m = 0.0;
    double k_c = 0.0;              ///< ours: the k_c whose press depth equals the force-based one
    double paper_k_c = 0.0;        ///< the paper's value for this k_f
    double depth_force_m = 0.0;    ///< h_f
    double depth_constraint_m = 0.0;  ///< h_c at our k_c
};

/// The paper's identification for one k_f: bisection on k_c in [0, 1] until h_c = h_f.
Identification identify_k_c(const Scene& scene, double k_f_N_per_m, double paper_k_c, const PressSpec& base);

}  // namespace oph::haptics
