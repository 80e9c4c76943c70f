// The study's outputs (issue 7): study.csv (one row per configuration, read back by the
// tests), study.md (the answer, the references, the table) and study.png (error against
// time per step, log scales, one series per knob, the Pareto front marked).
#pragma once

#include <string>
#include <vector>

#include "app/study/sweep.hpp"

namespace oph::study {

/// The CSV header: scenario, coupling, iterations, substeps, particles, projections,
/// time_us, time_min_us, vertex_rms_mm, vertex_max_mm, force_err_N, residual,
/// reference_residual, energy_drift, diverged, common_rms_mm, common_max_mm,
/// common_force_err_N, torque_err_Nm (residuals in m, energy in J, torque in N m).
std::string csv_header();
void write_csv(const StudyResult& result, const std::string& path);
/// Parses a file write_csv wrote; std::runtime_error naming the file, line and column for
/// anything else.
std::vector<Row> read_csv(const std::string& path);

/// One equal-cost pair: n_s = P with one substep against one iteration with P substeps.
struct EqualCost {
    std::string scenario;
    CouplingDesc::Kind coupling = CouplingDesc::Kind::None;
    int projections = 0;  ///< P = n_s x substeps of both
    const Row* iterations = nullptr;  ///< n_s = P, 1 substep
    const Row* substeps = nullptr;    ///< n_s = 1, P substeps
};
/// Every such pair the rows hold, at each scenario's own particle count.
std::vector<EqualCost> equal_cost_pairs(const StudyResult& result);

/// The vertex RMS error (mm) of one series at a given step time, interpolated log-log
/// between its measured points: the iterations series (1 substep, n_s varies) or the
/// substeps series (n_s 1). NaN outside the series' time span.
double error_at_time(const StudyResult& result, const std::string& scenario, CouplingDesc::Kind coupling,
                     int particles, bool iterations_series, double time_us);

/// Rows of one scenario, coupling and particle count on the Pareto front of vertex RMS
/// error against time, by increasing time.
std::vector<const Row*> pareto_rows(const StudyResult& result, const std::string& scenario,
                                    CouplingDesc::Kind coupling, int particles);

void write_markdown(const StudyResult& result, const std::string& command, const std::string& path);
void write_plot(const StudyResult& result, const std::string& path);

}  // namespace oph::study
