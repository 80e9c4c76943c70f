#include "app/study/sweep.hpp"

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
    s.reference_substeps_divisor = 4;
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

Row compare(const Config& c, const Trace& run, const Trace& ref) {
    if (run.surfaces.size() != ref.surfaces.size() || run.forces_N.size() != ref.forces_N.size())
        throw std::invalid_argument("compare: the run has " + std::to_string(run.surfaces.size()) +
                                    " window steps, the reference " + std::to_string(ref.surfaces.size()));
    Row r;
    r.config = c;
    r.config.particles = run.particles;
    double sum2 = 0.0, max = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < run.surfaces.size(); ++k) {
        const PointError e = point_error(run.surfaces[k], ref.surfaces[k]);
        sum2 += e.rms_m * e.rms_m * static_cast<double>(run.surfaces[k].size());
        count += run.surfaces[k].size();
        max = std::max(max, e.max_m);
    }
    r.vertex_rms_mm = count ? 1e3 * std::sqrt(sum2 / static_cast<double>(count)) : 0.0;
    r.vertex_max_mm = 1e3 * max;
    double f2 = 0.0;
    for (std::size_t k = 0; k < run.forces_N.size(); ++k) f2 += (run.forces_N[k] - ref.forces_N[k]).squaredNorm();
    r.force_err_N = run.forces_N.empty() ? 0.0 : std::sqrt(f2 / static_cast<double>(run.forces_N.size()));
    r.residual_m = run.residual_m;
    r.reference_residual_m = ref.residual_m;
    r.energy_drift_J = (run.energy_end_J - run.energy_start_J) - (ref.energy_end_J - ref.energy_start_J);
    return r;
}

namespace {

double mean(const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string describe(const Config& c) {
    std::ostringstream o;
    o << c.scenario << " " << coupling_name(c.coupling) << " n_s " << c.iterations << " x " << c.substeps;
    if (c.particles) o << " p " << c.particles;
    return o.str();
}

}  // namespace

Trace reference_trace(const Config& c, int iterations, int substeps, double* correction_mm) {
    const Scenario& sc = find_scenario(c.scenario);
    Config lo = c, hi = c;
    lo.iterations = iterations;
    hi.iterations = 2 * iterations;
    lo.substeps = hi.substeps = substeps;
    const Trace a = run_config(sc, lo);
    Trace t = run_config(sc, hi);
    // error ~ C / n: T(∞) ≈ 2 T(2n) - T(n)
    double sum2 = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < t.surfaces.size(); ++k)
        for (std::size_t v = 0; v < t.surfaces[k].size(); ++v) {
            const Vec3 d = t.surfaces[k][v] - a.surfaces[k][v];
            t.surfaces[k][v] += d;
            sum2 += d.squaredNorm();
            ++count;
        }
    for (std::size_t k = 0; k < t.forces_N.size(); ++k) t.forces_N[k] = 2.0 * t.forces_N[k] - a.forces_N[k];
    t.energy_start_J = 2.0 * t.energy_start_J - a.energy_start_J;
    t.energy_end_J = 2.0 * t.energy_end_J - a.energy_end_J;
    if (correction_mm) *correction_mm = count ? 1e3 * std::sqrt(sum2 / static_cast<double>(count)) : 0.0;
    return t;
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
    std::map<Key, std::size_t> ref_index;
    std::vector<Trace> refs;
    for (const Config& c : configs) {
        if (ref_index.count(key_of(c))) continue;
        Config rc = c;
        rc.iterations = spec.reference_iterations;
        rc.substeps = std::max(1, find_scenario(c.scenario).reference_substeps / spec.reference_substeps_divisor);
        ref_index[key_of(c)] = refs.size();
        refs.push_back(Trace{});
        result.references.push_back(ReferenceInfo{rc, 0.0, 0.0});
    }
    const int total = static_cast<int>(refs.size() + configs.size() * static_cast<std::size_t>(spec.timing_rounds));
    int done = 0;
    // references first (each once: their time is reported, not compared)
    for (std::size_t k = 0; k < refs.size(); ++k) {
        ReferenceInfo& info = result.references[k];
        refs[k] = reference_trace(info.config, info.config.iterations, info.config.substeps, &info.correction_mm);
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
            if (round == 0) result.rows[idx] = compare(c, t, refs[ref_index.at(key_of(c))]);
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
