// The sweep of the study (issue 7): every configuration of iterations x substeps x
// couplings x particle counts on the chosen scenarios, each compared with its converged
// reference (the same scenario, coupling and particle count at many substeps and
// iterations), timed as the median over interleaved rounds.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "app/study/scenario.hpp"

namespace oph::study {

struct SweepSpec {
    std::vector<std::string> scenarios;  ///< names (builtin_scenarios)
    std::vector<int> iterations{1, 2, 4, 8, 16, 32, 64};
    std::vector<int> substeps{1, 2, 4, 8, 16};
    std::vector<CouplingDesc::Kind> couplings{CouplingDesc::Kind::ForceBased, CouplingDesc::Kind::HapticConstraint,
                                              CouplingDesc::Kind::Xpbd};
    /// The first this many of each scenario's particle counts. The scenario's own count is
    /// swept with every coupling, the others with the haptic constraint only (the coupling
    /// the study's question is about; the first coupling listed if it is not).
    int particle_counts = 4;
    /// The converged reference (reference_trace): Richardson extrapolation in n_s of runs
    /// at n and 2n iterations (the linearised stiffness k' = 1 - (1 - k)^(1/n) makes OP's
    /// answer move as 1/n: measured 2.2e-3 mm from 32 to 64 and 1.1e-3 mm from 64 to 128 on
    /// the box), at S/4, S/2 and S substeps, then Richardson extrapolation in the step at
    /// the order the three levels show; S is each scenario's reference_substeps divided by
    /// this.
    int reference_iterations = 64;
    int reference_substeps_divisor = 1;
    int timing_rounds = 5;           ///< runs per configuration; time is their median
    unsigned seed = 1;               ///< order of each round
};

/// The full study: all four scenarios, every knob value above.
SweepSpec full_spec();
/// The quick study: n_s 1, 4, 16; substeps 1, 4, 16; bunny at 80 and 40 particles;
/// references at half the full substeps and n_s 32 (and 64); 3 rounds.
SweepSpec quick_spec();
/// "" or what is wrong ("iterations = 0: must be at least 1", unknown scenario, ...).
std::string spec_problem(const SweepSpec& spec);

/// One configuration's result (one CSV row). Errors are against the reference.
struct Row {
    Config config;                    ///< particles filled in with the placed count
    /// Physics step time (µs): the median over rounds of each run's median step (the median
    /// of a run drops the steps another process preempted).
    double time_us = 0.0;
    double time_min_us = 0.0;         ///< the fastest round's median step
    double vertex_rms_mm = 0.0;       ///< RMS over surface vertices and window steps
    double vertex_max_mm = 0.0;       ///< max over the same
    double force_err_N = 0.0;         ///< RMS over window steps of |F - F_ref|
    double torque_err_Nm = 0.0;       ///< RMS over window steps of |tau - tau_ref| (a 6-DOF tool's; else 0)
    double residual_m = 0.0;          ///< shape_matching_residual at the end
    double reference_residual_m = 0.0;
    double energy_drift_J = 0.0;      ///< (E_end - E_start) - (E_end - E_start)_ref over the window
    /// The run blew up: its surface is somewhere further from the reference's than the
    /// reference object's own bounding-box diagonal (or not finite).
    bool diverged = false;
    /// Against the scenario's common fine reference (its highest particle count swept, the
    /// particle series' coupling): what the particle count costs on top of n_s and
    /// substeps. NaN for rows outside the particle series or with one count.
    double common_rms_mm = std::nan("");
    double common_max_mm = std::nan("");
    double common_force_err_N = std::nan("");
    int projections() const { return config.iterations * config.substeps; }
};

/// Row of `run` against `reference` (their windows must match).
Row compare(const Config& config, const Trace& run, const Trace& reference);
/// Fills row's common_* errors: `run` against the common fine `reference`.
void compare_common(Row& row, const Trace& run, const Trace& reference);

struct ReferenceInfo {
    Config config;                 ///< iterations = n (extrapolated from n and 2n)
    double time_us = 0.0;          ///< one step at 2n iterations
    double residual_m = 0.0;       ///< at 2n iterations
    /// Size of the n_s extrapolation's correction, RMS over vertices and window (mm): how
    /// far the 2n-iteration run is from the n_s-extrapolated one (at S substeps).
    double correction_mm = 0.0;
    /// The step: the observed order p of the n_s-extrapolated runs R(S/4), R(S/2), R(S),
    /// log2(|R(S/2) - R(S/4)| / |R(S) - R(S/2)|) (surface RMS), and the size of the step
    /// extrapolation's correction (R(S) - R(S/2)) / (2^p - 1), RMS (mm).
    double order_h = 0.0;
    double step_correction_mm = 0.0;
    double level_change_mm = 0.0;  ///< |R(S) - R(S/2)|, RMS (mm)
    bool converged_in_step = false;  ///< p >= 1: extrapolated in the step; else R(S) as is
    bool common = false;           ///< the scenario's common fine reference (particle series)
};

/// What reference_trace measured on its way.
struct ReferenceStats {
    double correction_mm = 0.0;
    double order_h = 0.0;
    double step_correction_mm = 0.0;
    double level_change_mm = 0.0;
    bool converged_in_step = false;
};

/// The converged reference of a configuration's scenario, coupling and particle count,
/// `substeps` = S: at each of S/4, S/2 and S substeps, 2 T(2n) - T(n) (n = iterations) for
/// surfaces, forces and energies; then R(S) + (R(S) - R(S/2)) / (2^p - 1) at the observed
/// order p (at most 4) where p >= 1, R(S) otherwise; T(2n, S)'s residual. S must be a
/// multiple of 4.
Trace reference_trace(const Config& config, int iterations, int substeps, double* correction_mm = nullptr,
                      ReferenceStats* stats = nullptr);

struct StudyResult {
    SweepSpec spec;
    std::vector<Row> rows;              ///< in configuration order (configurations())
    std::vector<ReferenceInfo> references;
    double wall_s = 0.0;
};

/// Every configuration the spec sweeps, in a fixed order: scenario, coupling, particles,
/// substeps, iterations (bar-sag has the one coupling "none").
std::vector<Config> configurations(const SweepSpec& spec);

/// Called after every run: done of total, and what ran.
using Progress = std::function<void(int done, int total, const std::string& what)>;

/// Runs the study. Throws std::invalid_argument with spec_problem.
StudyResult run_study(const SweepSpec& spec, const Progress& progress = {});

}  // namespace oph::study
