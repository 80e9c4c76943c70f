#include "app/study/sweep.hpp"

#include "haptics/rt/stats.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "app/study/metrics.hpp"

namespace oph::study {

SweepSpec full_spec() {
    SweepSpec s;
    for (const Scenario& sc : builtin_scenarios()) s.scenarios.push_back(sc.name);
    return s;
}

SweepSpec quick_spec() {
    SweepSpec s = full_spec();
    s.iterations = {1, 4, 16};
    s.substeps = {1, 4, 16};
    s.reference_iterations = 32;
    s.reference_substeps_divisor = 2;
    s.timing_rounds = 3;
    s.particle_counts = 2;  // bunny: 80 and 40
    return s;
}

namespace {

std::string check_list(const char* field, const std::vector<int>& v, int hi) {
    if (v.empty()) return std::string(field) + ": empty";
    for (int x : v)
        if (x < 1 || x > hi) {
            std::ostringstream o;
            o << field << " = " << x << ": must be in [1, " << hi << "]";
            return o.str();
        }
    return "";
}

}  // namespace

std::string spec_problem(const SweepSpec& s) {
    if (s.scenarios.empty()) return "scenarios: none chosen";
    for (const std::string& n : s.scenarios) {
        try {
            find_scenario(n);
        } catch (const std::invalid_argument& e) {
            return e.what();
        }
    }
    if (std::string p = check_list("iterations", s.iterations, 1000); !p.empty()) return p;
    if (std::string p = check_list("substeps", s.substeps, 1000); !p.empty()) return p;
    if (std::string p = check_list("reference_iterations", {s.reference_iterations}, 10000); !p.empty()) return p;
    if (std::string p = check_list("reference_substeps_divisor", {s.reference_substeps_divisor}, 256); !p.empty())
        return p;
    if (std::string p = check_list("timing_rounds", {s.timing_rounds}, 100); !p.empty()) return p;
    if (std::string p = check_list("particle_counts", {s.particle_counts}, 100); !p.empty()) return p;
    if (s.couplings.empty()) return "couplings: empty";
    for (CouplingDesc::Kind k : s.couplings)
        if (k == CouplingDesc::Kind::None) return "couplings: 'none' is implied for bar-sag and not a press coupling";
    return "";
}

std::vector<Config> configurations(const SweepSpec& s) {
    std::vector<Config> out;
    for (const std::string& name : s.scenarios) {
        const Scenario& sc = find_scenario(name);
        std::vector<CouplingDesc::Kind> couplings = s.couplings;
        if (!sc.coupled()) couplings = {CouplingDesc::Kind::None};
        std::vector<int> particles = sc.particles;
        if (particles.size() > static_cast<std::size_t>(s.particle_counts))
            particles.resize(static_cast<std::size_t>(s.particle_counts));
        bool has_constraint = false;
        for (CouplingDesc::Kind k : couplings) has_constraint = has_constraint || k == CouplingDesc::Kind::HapticConstraint;
        const CouplingDesc::Kind particle_coupling = has_constraint ? CouplingDesc::Kind::HapticConstraint : couplings[0];
        for (CouplingDesc::Kind k : couplings)
            for (std::size_t pi = 0; pi < particles.size(); ++pi) {
                if (pi > 0 && k != particle_coupling) continue;
                const int p = particles[pi];
                for (int sub : s.substeps)
                    for (int it : s.iterations) out.push_back(Config{name, k, it, sub, p});
            }
    }
    return out;
}

namespace {

struct Errors {
    double rms_mm = 0.0, max_mm = 0.0, force_N = 0.0, torque_Nm = 0.0;
};

// RMS over window steps of |a_k - b_k| (0 for none)
double rms_difference(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
    double sum2 = 0.0;
    for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) sum2 += (a[k] - b[k]).squaredNorm();
    return a.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(a.size()));
}

// Surface RMS and max over vertices and window steps, RMS force error over window steps.
Errors errors_of(const Trace& run, const Trace& ref) {
    if (run.surfaces.size() != ref.surfaces.size() || run.forces_N.size() != ref.forces_N.size() ||
        run.torques_Nm.size() != ref.torques_Nm.size())
        throw std::invalid_argument("compare: the run has " + std::to_string(run.surfaces.size()) +
                                    " window steps, the reference " + std::to_string(ref.surfaces.size()));
    Errors e;
    double sum2 = 0.0, max = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < run.surfaces.size(); ++k) {
        if (run.surfaces[k].size() != ref.surfaces[k].size())
            throw std::invalid_argument("compare: the run's surface has " + std::to_string(run.surfaces[k].size()) +
                                        " vertices, the reference's " + std::to_string(ref.surfaces[k].size()));
        const PointError p = point_error(run.surfaces[k], ref.surfaces[k]);
        sum2 += p.rms_m * p.rms_m * static_cast<double>(run.surfaces[k].size());
        count += run.surfaces[k].size();
        max = std::isfinite(p.max_m) ? std::max(max, p.max_m) : p.max_m;
        if (!std::isfinite(max)) break;
    }
    e.rms_mm = count ? 1e3 * std::sqrt(sum2 / static_cast<double>(count)) : 0.0;
    e.max_mm = 1e3 * max;
    e.force_N = rms_difference(run.forces_N, ref.forces_N);
    e.torque_Nm = rms_difference(run.torques_Nm, ref.torques_Nm);
    return e;
}

// Diagonal of the bounding box of the reference's first window surface (mm).
double size_mm(const Trace& ref) {
    if (ref.surfaces.empty() || ref.surfaces.front().empty()) return 0.0;
    Vec3 lo = ref.surfaces.front().front(), hi = lo;
    for (const Vec3& p : ref.surfaces.front()) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return 1e3 * (hi - lo).norm();
}

}  // namespace

void compare_common(Row& r, const Trace& run, const Trace& ref) {
    const Errors e = errors_of(run, ref);
    r.common_rms_mm = e.rms_mm;
    r.common_max_mm = e.max_mm;
    r.common_force_err_N = e.force_N;
}

Row compare(const Config& c, const Trace& run, const Trace& ref) {
    const Errors e = errors_of(run, ref);
    Row r;
    r.config = c;
    r.config.particles = run.particles;
    r.vertex_rms_mm = e.rms_mm;
    r.vertex_max_mm = e.max_mm;
    r.force_err_N = e.force_N;
    r.torque_err_Nm = e.torque_Nm;
    r.diverged = !std::isfinite(e.max_mm) || !std::isfinite(e.force_N) || !std::isfinite(e.torque_Nm) ||
                 e.max_mm > size_mm(ref);
    r.residual_m = run.residual_m;
    r.reference_residual_m = ref.residual_m;
    r.energy_drift_J = (run.energy_end_J - run.energy_start_J) - (ref.energy_end_J - ref.energy_start_J);
    return r;
}

namespace {

double mean(const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double median(const std::vector<double>& v) { return haptics::percentile(v, 0.5); }  // haptics/rt/stats.hpp

std::string describe(const Config& c) {
    std::ostringstream o;
    o << c.scenario << " " << to_string(c.coupling) << " n_s " << c.iterations << " x " << c.substeps;
    if (c.particles) o << " p " << c.particles;
    return o.str();
}

}  // namespace

namespace {

// T(2n) + (T(2n) - T(n)) = 2 T(2n) - T(n): error ~ C / n removed (surfaces, forces,
// energies); T(2n)'s residual and times. Returns the correction's RMS over vertices (mm).
double extrapolate(Trace& hi, const Trace& lo, double factor) {
    double sum2 = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < hi.surfaces.size(); ++k)
        for (std::size_t v = 0; v < hi.surfaces[k].size(); ++v) {
            const Vec3 d = factor * (hi.surfaces[k][v] - lo.surfaces[k][v]);
            hi.surfaces[k][v] += d;
            sum2 += d.squaredNorm();
            ++count;
        }
    for (std::size_t k = 0; k < hi.forces_N.size(); ++k) hi.forces_N[k] += factor * (hi.forces_N[k] - lo.forces_N[k]);
    for (std::size_t k = 0; k < hi.torques_Nm.size(); ++k)
        hi.torques_Nm[k] += factor * (hi.torques_Nm[k] - lo.torques_Nm[k]);
    hi.energy_start_J += factor * (hi.energy_start_J - lo.energy_start_J);
    hi.energy_end_J += factor * (hi.energy_end_J - lo.energy_end_J);
    return count ? 1e3 * std::sqrt(sum2 / static_cast<double>(count)) : 0.0;
}

double surface_rms_mm(const Trace& a, const Trace& b) {
    double sum2 = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < a.surfaces.size(); ++k)
        for (std::size_t v = 0; v < a.surfaces[k].size(); ++v) {
            sum2 += (a.surfaces[k][v] - b.surfaces[k][v]).squaredNorm();
            ++count;
        }
    return count ? 1e3 * std::sqrt(sum2 / static_cast<double>(count)) : 0.0;
}

// 2 T(2n, s) - T(n, s)
Trace extrapolated_in_iterations(const Scenario& sc, Config c, int n, int s, double* correction_mm) {
    c.substeps = s;
    c.iterations = n;
    const Trace lo = run_config(sc, c);
    c.iterations = 2 * n;
    Trace hi = run_config(sc, c);
    const double corr = extrapolate(hi, lo, 1.0);
    if (correction_mm) *correction_mm = corr;
    return hi;
}

}  // namespace

Trace reference_trace(const Config& c, int iterations, int substeps, double* correction_mm, ReferenceStats* stats) {
    if (substeps < 4 || substeps % 4 != 0)
        throw std::invalid_argument("reference substeps = " + std::to_string(substeps) + ": must be a multiple of 4");
    if (iterations < 1) throw std::invalid_argument("reference iterations = " + std::to_string(iterations));
    const Scenario& sc = find_scenario(c.scenario);
    ReferenceStats st;
    const Trace r4 = extrapolated_in_iterations(sc, c, iterations, substeps / 4, nullptr);
    const Trace r2 = extrapolated_in_iterations(sc, c, iterations, substeps / 2, nullptr);
    Trace r1 = extrapolated_in_iterations(sc, c, iterations, substeps, &st.correction_mm);
    // error ~ C h^p in the step h = dt / S: observed p from the three levels (surface RMS),
    // then R(∞) ≈ R(S) + (R(S) - R(S/2)) / (2^p - 1) where the levels converge (p ≥ 1).
    // Where they do not (the bunny's proxy hands the contact between faces at a skin of
    // 0.01 mm: its answer moves by about that at every halving), R(S) is kept as it is.
    const double d_coarse = surface_rms_mm(r2, r4), d_fine = surface_rms_mm(r1, r2);
    st.level_change_mm = d_fine;
    double p = (d_fine > 0.0 && d_coarse > 0.0) ? std::log2(d_coarse / d_fine) : 0.0;
    if (!std::isfinite(p)) p = 0.0;
    st.order_h = p;
    st.converged_in_step = p >= 1.0;
    if (st.converged_in_step) st.step_correction_mm = extrapolate(r1, r2, 1.0 / (std::pow(2.0, std::min(p, 4.0)) - 1.0));
    if (correction_mm) *correction_mm = st.correction_mm;
    if (stats) *stats = st;
    return r1;
}

namespace {

using Key = std::tuple<std::string, int, int>;  // scenario, coupling, particles
Key key_of(const Config& c) { return {c.scenario, static_cast<int>(c.coupling), c.particles}; }

}  // namespace

StudyResult run_study(const SweepSpec& spec, const Progress& progress) {
    if (const std::string p = spec_problem(spec); !p.empty()) throw std::invalid_argument("study: " + p);
    const auto t0 = std::chrono::steady_clock::now();
    StudyResult result;
    result.spec = spec;
    const std::vector<Config> configs = configurations(spec);
    // the common fine reference of each scenario whose particle count is swept: the
    // particle series' coupling at the highest count swept (all counts share the surface)
    std::map<std::string, Config> common;  // scenario -> its highest-count configuration
    for (const Config& c : configs) {
        bool several = false;
        for (const Config& o : configs)
            several = several || (o.scenario == c.scenario && o.coupling == c.coupling && o.particles != c.particles);
        if (!several) continue;
        auto it = common.find(c.scenario);
        if (it == common.end() || c.particles > it->second.particles) common[c.scenario] = c;
    }
    auto in_particle_series = [&](const Config& c) {
        const auto it = common.find(c.scenario);
        return it != common.end() && it->second.coupling == c.coupling;
    };
    std::map<Key, std::size_t> ref_index;
    std::vector<Trace> refs;
    for (const Config& c : configs) {
        if (ref_index.count(key_of(c))) continue;
        Config rc = c;
        rc.iterations = spec.reference_iterations;
        const int s = find_scenario(c.scenario).reference_substeps / spec.reference_substeps_divisor;
        rc.substeps = std::max(4, s - s % 4);
        ref_index[key_of(c)] = refs.size();
        refs.push_back(Trace{});
        ReferenceInfo info{rc, 0.0, 0.0};
        const auto cm = common.find(c.scenario);
        info.common = cm != common.end() && key_of(cm->second) == key_of(c);
        result.references.push_back(info);
    }
    const int total = static_cast<int>(refs.size() + configs.size() * static_cast<std::size_t>(spec.timing_rounds));
    int done = 0;
    // references first (each once: their time is reported, not compared)
    for (std::size_t k = 0; k < refs.size(); ++k) {
        ReferenceInfo& info = result.references[k];
        ReferenceStats st;
        refs[k] = reference_trace(info.config, info.config.iterations, info.config.substeps, nullptr, &st);
        info.correction_mm = st.correction_mm;
        info.order_h = st.order_h;
        info.step_correction_mm = st.step_correction_mm;
        info.level_change_mm = st.level_change_mm;
        info.converged_in_step = st.converged_in_step;
        info.time_us = mean(refs[k].step_us);
        info.residual_m = refs[k].residual_m;
        info.config.particles = refs[k].particles;
        if (progress) progress(++done, total, "reference " + describe(info.config));
    }
    // rounds: every configuration once per round, in an order shuffled per round, so
    // machine drift spreads over all settings; round 0 also measures accuracy
    result.rows.resize(configs.size());
    std::vector<std::vector<double>> times(configs.size());
    std::vector<std::size_t> order(configs.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    for (int round = 0; round < spec.timing_rounds; ++round) {
        std::mt19937 rng(spec.seed + static_cast<unsigned>(round));
        std::shuffle(order.begin(), order.end(), rng);
        for (std::size_t idx : order) {
            const Config& c = configs[idx];
            const Trace t = run_config(find_scenario(c.scenario), c);
            if (round == 0) {
                result.rows[idx] = compare(c, t, refs[ref_index.at(key_of(c))]);
                if (in_particle_series(c))
                    compare_common(result.rows[idx], t, refs[ref_index.at(key_of(common.at(c.scenario)))]);
            }
            times[idx].push_back(median(t.step_us));
            if (progress) progress(++done, total, describe(c));
        }
    }
    for (std::size_t i = 0; i < configs.size(); ++i) {
        result.rows[i].time_us = median(times[i]);
        result.rows[i].time_min_us = *std::min_element(times[i].begin(), times[i].end());
    }
    result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

}  // namespace oph::study
