#include "app/trials/run/analysis.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "app/report/plot.hpp"
#include "app/trials/run/session_files.hpp"
#include "app/trials/run/session_runner.hpp"
#include "app/trials/seeded_rng.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::trials {

namespace fs = std::filesystem;

namespace {

/// A trials.csv's columns by name, from its header: files written before a column was added
/// (the `estimate` of 17 December) read the same.
using Columns = std::map<std::string, std::size_t>;

struct CsvRow {
    std::vector<std::string> f;
    std::string where;  ///< "FILE:LINE"
    std::shared_ptr<const Columns> columns;
    const std::string& at(const char* name) const {
        static const std::string none;
        const auto it = columns->find(name);
        if (it != columns->end()) return f[it->second];
        if (std::string(name) == "estimate") return none;  // older files: no estimate
        throw std::runtime_error(where.substr(0, where.rfind(':')) + ":1: no column '" + name + "' in the header");
    }
    double number(const char* name) const {
        const std::string& v = at(name);
        try {
            std::size_t used = 0;
            const double x = std::stod(v, &used);
            if (used == v.size() && std::isfinite(x)) return x;
        } catch (const std::exception&) {
        }
        throw std::runtime_error(where + ": " + name + " = '" + v + "': expected a finite number");
    }
};

std::vector<CsvRow> read_rows(const fs::path& csv) {
    std::ifstream in(csv);
    std::vector<CsvRow> rows;
    std::string line;
    int n = 0;
    auto columns = std::make_shared<Columns>();
    std::size_t width = 0;
    while (std::getline(in, line)) {
        ++n;
        if (n == 1) {  // the header
            const std::vector<std::string> names = split_csv(line);
            for (std::size_t k = 0; k < names.size(); ++k) (*columns)[names[k]] = k;
            width = names.size();
            continue;
        }
        CsvRow r{split_csv(line), csv.string() + ":" + std::to_string(n), columns};
        if (r.f.size() != width)
            throw std::runtime_error(csv.string() + ":" + std::to_string(n) + ": " + std::to_string(r.f.size()) +
                                     " fields, the header has " + std::to_string(width));
        rows.push_back(std::move(r));
    }
    return rows;
}

double felt(double force_N, double deflection_m) { return deflection_m > 0.0 ? force_N / deflection_m : 0.0; }

std::string png_for(const ConditionResult& c, const fs::path& out) {
    report::PlotSpec spec;
    spec.title = c.block + ": P(comparison judged stiffer), " + to_string(c.fit.function) + " fit";
    spec.x_label = "comparison stiffness felt (N/m)";
    spec.y_label = "proportion";
    spec.y_range = report::AxisRange{0.0, 1.0};
    report::Series points{"data", {}, {}, report::palette(0)};
    points.line = false;
    points.markers = true;
    double lo = 1e300, hi = -1e300;
    for (const LevelCount& l : c.levels) {
        points.x.push_back(l.x);
        points.y.push_back(static_cast<double>(l.k) / l.n);
        lo = std::min(lo, l.x);
        hi = std::max(hi, l.x);
    }
    report::Series curve{std::string(to_string(c.fit.function)) + " fit", {}, {}, report::palette(1)};
    for (int i = 0; i <= 100; ++i) {
        const double x = lo + (hi - lo) * i / 100.0;
        curve.x.push_back(x);
        curve.y.push_back(c.fit.p(x));
    }
    spec.series = {points, curve};
    const std::string path = (out / (c.block + ".png")).string();
    report::write_png(report::render_plot(spec), path);
    return path;
}

std::string png_for(const MagnitudeResult& m, const fs::path& out) {
    report::PlotSpec spec;
    spec.title = m.block + ": magnitude estimates, m = c K^a";
    spec.x_label = "stiffness felt (N/m)";
    spec.y_label = "magnitude (geometric mean)";
    spec.log_x = spec.log_y = true;
    report::Series points{"data", {}, {}, report::palette(0)};
    points.line = false;
    points.markers = true;
    for (const MagnitudeLevel& l : m.levels) {
        points.x.push_back(l.x_N_per_m);
        points.y.push_back(l.geometric_mean);
    }
    report::Series curve{"power law fit", {}, {}, report::palette(1)};
    const double lo = m.levels.front().x_N_per_m, hi = m.levels.back().x_N_per_m;
    for (int i = 0; i <= 50; ++i) {
        const double x = lo * std::pow(hi / lo, i / 50.0);
        curve.x.push_back(x);
        curve.y.push_back(m.scale * std::pow(x, m.exponent));
    }
    spec.series = {points, curve};
    const std::string path = (out / (m.block + ".png")).string();
    report::write_png(report::render_plot(spec), path);
    return path;
}

/// Least squares of y on x: slope, intercept and r^2.
void least_squares(const std::vector<double>& x, const std::vector<double>& y, double& slope, double& intercept,
                   double& r2) {
    const double n = static_cast<double>(x.size());
    double mx = 0.0, my = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) mx += x[i] / n, my += y[i] / n;
    double sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
        syy += (y[i] - my) * (y[i] - my);
    }
    slope = sxx > 0.0 ? sxy / sxx : std::nan("");
    intercept = my - slope * mx;
    r2 = sxx > 0.0 && syy > 0.0 ? sxy * sxy / (sxx * syy) : 1.0;
}

/// Reversals of a staircase's level sequence: where the direction of change flips.
std::vector<double> reversals_of(const std::vector<double>& levels) {
    std::vector<double> out;
    int direction = 0;
    for (std::size_t i = 1; i < levels.size(); ++i) {
        const double d = levels[i] - levels[i - 1];
        if (d == 0.0) continue;
        const int dir = d > 0.0 ? 1 : -1;
        if (direction != 0 && dir != direction) out.push_back(levels[i - 1]);
        direction = dir;
    }
    return out;
}

void write_table(const std::vector<std::pair<std::string, CsvRow>>& rows, const fs::path& out) {
    const std::string path = (out / "trials.tsv.gz").string();
    gzFile gz = gzopen(path.c_str(), "wb");
    if (!gz) throw std::runtime_error("cannot write " + path);
    for (const auto& [session, r] : rows) {
        std::string line = session;
        for (const std::string& c : trial_columns()) line += "\t" + r.at(c.c_str());  // this version's order
        line += "\n";
        if (gzwrite(gz, line.data(), static_cast<unsigned>(line.size())) != static_cast<int>(line.size())) {
            gzclose(gz);
            throw std::runtime_error("cannot write " + path);
        }
    }
    if (gzclose(gz) != Z_OK) throw std::runtime_error("cannot write " + path);
    nlohmann::ordered_json j;
    std::vector<std::string> columns{"session"};
    for (const std::string& c : trial_columns()) columns.push_back(c);
    j["Columns"] = columns;
    j["Description"] = "every session's trials.csv rows under the analysed folder, one per planned trial";
    write_file_atomically((out / "trials.json").string(), j.dump(2) + "\n");
}

}  // namespace

MagnitudeResult fit_power_law(const std::vector<double>& stimulus, const std::vector<double>& magnitude, int bootstrap,
                              std::uint64_t seed) {
    if (stimulus.size() != magnitude.size()) throw std::invalid_argument("power law: stimulus and magnitude counts differ");
    std::vector<double> lx, ly;
    for (std::size_t i = 0; i < stimulus.size(); ++i) {
        if (!(stimulus[i] > 0.0) || !(magnitude[i] > 0.0) || !std::isfinite(stimulus[i]) || !std::isfinite(magnitude[i]))
            throw std::invalid_argument("power law: trial " + std::to_string(i) + " has stimulus " +
                                        std::to_string(stimulus[i]) + " and magnitude " + std::to_string(magnitude[i]) +
                                        ": both must be finite and above 0");
        lx.push_back(std::log10(stimulus[i]));
        ly.push_back(std::log10(magnitude[i]));
    }
    if (lx.empty() || *std::min_element(lx.begin(), lx.end()) == *std::max_element(lx.begin(), lx.end()))
        throw std::invalid_argument("power law: needs at least two distinct stimuli");
    MagnitudeResult m;
    m.trials = static_cast<int>(lx.size());
    double intercept = 0.0;
    least_squares(lx, ly, m.exponent, intercept, m.r2);
    m.scale = std::pow(10.0, intercept);
    m.exponent_lo = m.exponent_hi = m.exponent;
    if (bootstrap <= 0) return m;
    SeededRng rng(seed);
    std::vector<double> slopes, bx(lx.size()), by(ly.size());
    for (int b = 0; b < bootstrap; ++b) {
        for (std::size_t i = 0; i < lx.size(); ++i) {
            const std::size_t j = static_cast<std::size_t>(rng.below(static_cast<std::uint64_t>(lx.size())));
            bx[i] = lx[j];
            by[i] = ly[j];
        }
        double slope = 0.0, c = 0.0, r2 = 0.0;
        least_squares(bx, by, slope, c, r2);
        if (std::isfinite(slope)) slopes.push_back(slope);  // a resample of one stimulus has none
    }
    if (!slopes.empty()) {
        m.exponent_lo = haptics::percentile(slopes, 0.025);
        m.exponent_hi = haptics::percentile(slopes, 0.975);
    }
    return m;
}

StudyAnalysis analyze_study(const std::string& dir, PsychometricFunction function) {
    std::vector<fs::path> files;
    std::error_code ec;
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (it->path().filename() == "trials.csv") files.push_back(it->path());
    if (ec) throw std::runtime_error("cannot read " + dir + ": " + ec.message());
    if (files.empty()) throw std::runtime_error(dir + ": no trials.csv under it (run 'trials run' first)");
    std::sort(files.begin(), files.end());
    StudyAnalysis a;
    a.sessions = static_cast<int>(files.size());
    const fs::path out = fs::path(dir) / "analysis";
    fs::create_directories(out, ec);
    if (ec) throw std::runtime_error("cannot create " + out.string() + ": " + ec.message());
    // block -> comparison -> (x sum, n, k), and the reference's felt stiffness
    struct Acc {
        std::string reference;
        double ref_sum = 0.0;
        int ref_n = 0;
        std::map<std::string, LevelCount> by_condition;
        std::map<std::string, double> x_sum;
    };
    std::map<std::string, Acc> blocks;
    struct MagnitudeAcc {
        std::vector<double> x, m;
        std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> by_condition;  ///< felt, log10 m
    };
    std::map<std::string, MagnitudeAcc> magnitudes;
    a.function = function;
    std::vector<std::pair<std::string, CsvRow>> all;
    for (const fs::path& csv : files) {
        const std::string session = fs::relative(csv.parent_path(), dir).string();
        std::map<std::string, std::vector<double>> stair_levels;
        std::map<std::string, QuestResult> quests;
        for (CsvRow& r : read_rows(csv)) {
            all.emplace_back(session, r);
            if (r.at("status") != "done") continue;
            ++a.trials;
            if (r.at("practice") == "1") continue;  // practice is no data
            if (r.at("procedure") == "staircase") {
                stair_levels[r.at("block")].push_back(r.number("level"));
                continue;
            }
            if (r.at("procedure") == "quest") {
                QuestResult& q = quests[r.at("block")];
                q.block = r.at("block");
                q.session_dir = csv.parent_path().string();
                ++q.trials;
                q.threshold = r.number("estimate");  // the posterior mean after this trial: the last one counts
                continue;
            }
            if (r.at("procedure") == "magnitude-estimation") {
                MagnitudeAcc& acc = magnitudes[r.at("block")];
                const double x = felt(r.number("peak_force_N"), r.number("peak_deflection_m"));
                const double m = r.number("response");
                if (!(x > 0.0) || !(m > 0.0))
                    throw std::runtime_error(r.where + ": a magnitude trial needs a felt stiffness and an answer above 0 "
                                             "(felt " + std::to_string(x) + " N/m, response " + r.at("response") + ")");
                acc.x.push_back(x);
                acc.m.push_back(m);
                auto& [xs, ms] = acc.by_condition[r.at("comparison")];
                xs.push_back(x);
                ms.push_back(std::log10(m));
                continue;
            }
            if (r.at("chose_comparison").empty()) continue;  // not a two-interval choice
            Acc& acc = blocks[r.at("block")];
            acc.reference = r.at("reference");
            acc.ref_sum += felt(r.number("reference_peak_force_N"), r.number("reference_peak_deflection_m"));
            ++acc.ref_n;
            LevelCount& l = acc.by_condition[r.at("comparison")];
            ++l.n;
            l.k += r.at("chose_comparison") == "1";
            acc.x_sum[r.at("comparison")] += felt(r.number("peak_force_N"), r.number("peak_deflection_m"));
        }
        for (const auto& [block, levels] : stair_levels) {
            StaircaseResult s;
            s.block = block;
            s.session_dir = csv.parent_path().string();
            s.trials = static_cast<int>(levels.size());
            s.reversal_levels = reversals_of(levels);
            double sum = 0.0;
            int n = 0;
            const std::size_t skip = s.reversal_levels.size() > 2 ? 2 : 0;  // the first two, when there are more
            for (std::size_t i = skip; i < s.reversal_levels.size(); ++i, ++n) sum += s.reversal_levels[i];
            s.threshold = n ? sum / n : std::nan("");
            a.staircases.push_back(s);
        }
        for (const auto& [block, q] : quests) a.quests.push_back(q);
    }
    for (auto& [block, acc] : blocks) {
        ConditionResult c;
        c.block = block;
        c.reference = acc.reference;
        c.reference_N_per_m = acc.ref_n ? acc.ref_sum / acc.ref_n : 0.0;
        for (auto& [cond, l] : acc.by_condition) {
            l.x = acc.x_sum[cond] / l.n;
            c.levels.push_back(l);
        }
        std::sort(c.levels.begin(), c.levels.end(), [](const LevelCount& p, const LevelCount& q) { return p.x < q.x; });
        if (c.levels.size() < 2) continue;
        c.fit = fit_psychometric(c.levels, function, 200, 1);
        c.weber = c.fit.jnd / c.reference_N_per_m;
        c.weber_lo = c.fit.jnd_lo / c.reference_N_per_m;
        c.weber_hi = c.fit.jnd_hi / c.reference_N_per_m;
        c.png = png_for(c, out);
        a.conditions.push_back(c);
    }
    for (const auto& [block, acc] : magnitudes) {
        MagnitudeResult m;
        if (*std::min_element(acc.x.begin(), acc.x.end()) < *std::max_element(acc.x.begin(), acc.x.end())) {
            m = fit_power_law(acc.x, acc.m, 200, 1);
        } else {  // every press felt the same: no slope to fit (the counts and means still stand)
            m.trials = static_cast<int>(acc.x.size());
            m.exponent = m.exponent_lo = m.exponent_hi = m.scale = m.r2 = std::nan("");
        }
        m.block = block;
        for (const auto& [cond, xm] : acc.by_condition) {
            MagnitudeLevel l;
            l.condition = cond;
            l.n = static_cast<int>(xm.first.size());
            for (std::size_t i = 0; i < xm.first.size(); ++i) {
                l.x_N_per_m += xm.first[i] / l.n;
                l.geometric_mean += xm.second[i] / l.n;
            }
            l.geometric_mean = std::pow(10.0, l.geometric_mean);
            m.levels.push_back(l);
        }
        std::sort(m.levels.begin(), m.levels.end(),
                  [](const MagnitudeLevel& p, const MagnitudeLevel& q) { return p.x_N_per_m < q.x_N_per_m; });
        if (std::isfinite(m.exponent)) m.png = png_for(m, out);
        a.magnitudes.push_back(m);
    }
    write_table(all, out);
    a.table = (out / "trials.tsv.gz").string();
    return a;
}

}  // namespace oph::trials
