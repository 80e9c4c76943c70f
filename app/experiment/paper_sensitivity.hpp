// The sensitivity study of the paper's baseline (method.md 6.1, issue 13): how the
// force-based coupling's mass scale s (CouplingDesc::force_mass_scale) and the physics step
// decide what the identification finds and how the force-based press behaves, on the
// paper's box under a scripted press. Beside each measured k_c, the single-particle model's.
#pragma once

#include <array>
#include <vector>

#include "app/experiment/paper_experiment.hpp"

namespace oph::haptics {

/// The linear divergence gain of the explicit coupling, (4 - 3k) / (1 - k) (method.md 6.1).
double divergence_gain(double stiffness);

struct SensitivityRow {
    double mass_scale = 1.0;
    double dt_s = 0.01;
    double K_N_per_m = 0.0;             ///< F_f / h_f at k_f = 100 N/m (the static stiffness met)
    double m_eff_kg = 0.0;              ///< force_effective_mass_kg
    double loop_gain = 0.0;             ///< at the largest k_f (300 N/m)
    std::array<Identification, 3> ids;  ///< at kPaperKf
};

/// The paper box `box` with force_mass_scale s and physics step dt_s.
HapticScene sensitivity_scene(const HapticScene& box, double mass_scale, double dt_s);

/// One row: the three identifications (each with its dynamic force-based press).
SensitivityRow sensitivity_row(const HapticScene& box, double mass_scale, double dt_s, const PressSpec& base);

/// Every (s, dt) of the study, rows in the order s-major; run on `threads` threads.
std::vector<SensitivityRow> sensitivity_study(const HapticScene& box, const std::vector<double>& mass_scales,
                                              const std::vector<double>& dts_s, const PressSpec& base, int threads);

}  // namespace oph::haptics
