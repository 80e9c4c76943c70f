#include "app/experiment/paper_tests.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/experiment/parallel_for.hpp"

namespace oph::haptics {

PaperTests run_paper_tests(const HapticScene& scene, const PressSpec& base) {
    PaperTests t;
    // twelve independent presses, two at a time
    parallel_for(12, 2, [&](std::size_t i) {
        PressSpec s = base;
        const std::size_t k = i % 3;
        const bool force = (i / 3) % 2 == 0;
        s.coupling = force ? CouplingDesc::Kind::ForceBased : CouplingDesc::Kind::HapticConstraint;
        if (i < 6) {
            s.k_f_N_per_m = kPaperKf[k];
            s.k_c = kPaperKc[k];  // the published pairs
            (force ? t.test1_force : t.test1_constraint)[k] = run_press(scene, s);
        } else {
            s.k_f_N_per_m = kPaperKf[2];
            s.k_c = kPaperKc[2];
            s.stiffness = kPaperStiffness[k];
            (force ? t.test2_force : t.test2_constraint)[k] = run_press(scene, s);
        }
    });
    return t;
}

namespace {

bool grows(const std::array<PressRun, 3>& runs) {
    for (const PressRun& r : runs)
        if (r.state == PressState::Diverged) return false;
    return runs[0].metrics.p2p_force_N < runs[1].metrics.p2p_force_N &&
           runs[1].metrics.p2p_force_N < runs[2].metrics.p2p_force_N;
}

bool steady(const std::array<PressRun, 3>& runs) {
    return std::all_of(runs.begin(), runs.end(), [](const PressRun& r) { return r.state == PressState::Stable; });
}

std::string p2ps(const std::array<PressRun, 3>& runs) {
    std::string s;
    char buf[64];
    for (const PressRun& r : runs) {
        if (r.state == PressState::Diverged) std::snprintf(buf, sizeof buf, "%sdiverged", s.empty() ? "" : ", ");
        else std::snprintf(buf, sizeof buf, "%s%.3g N (%s)", s.empty() ? "" : ", ", r.metrics.p2p_force_N, to_string(r.state));
        s += buf;
    }
    return s;
}

}  // namespace

PaperVerdict judge(const std::vector<Identification>& ids, const PaperTests& t) {
    PaperVerdict v;
    v.identification = !ids.empty();
    for (const Identification& id : ids) {
        const double err = std::abs(id.k_c - id.paper_k_c) / id.paper_k_c;
        v.max_k_c_error = std::max(v.max_k_c_error, err);
        if (id.saturated || !id.matched || err > kPairTolerance) v.identification = false;
    }
    v.test1_force_grows = grows(t.test1_force);
    v.test1_constraint_steady = steady(t.test1_constraint);
    v.test2_force_grows = grows(t.test2_force);
    v.test2_constraint_steady = steady(t.test2_constraint);
    for (const auto* runs : {&t.test1_force, &t.test2_force})
        for (const PressRun& r : *runs) v.force_diverged += r.state == PressState::Diverged;
    const auto ratio = [](const PressRun& f, const PressRun& c) {
        return f.state == PressState::Diverged ? 0.0 : f.metrics.p2p_force_N / std::max(c.metrics.p2p_force_N, 1e-12);
    };
    v.test1_ratio = ratio(t.test1_force[2], t.test1_constraint[2]);
    v.test2_ratio = ratio(t.test2_force[2], t.test2_constraint[2]);
    return v;
}

std::string verdict_markdown(const PaperVerdict& v, const std::vector<Identification>& ids, const PaperTests& t) {
    std::string md;
    char buf[512];
    std::string kcs;
    for (const Identification& id : ids) {
        std::snprintf(buf, sizeof buf, "%s%.3g%s", kcs.empty() ? "" : ", ", id.k_c, id.saturated ? " (saturated)" : "");
        kcs += buf;
    }
    const auto yes = [](bool b) { return b ? "reproduced" : "NOT reproduced"; };
    std::snprintf(buf, sizeof buf,
                  "- Identification (k_c = 0.075, 0.15, 0.225 within %.0f %%): %s. Ours: %s (largest error %.1f %%).\n",
                  100.0 * kPairTolerance, yes(v.identification), kcs.c_str(), 100.0 * v.max_k_c_error);
    md += buf;
    md += std::string("- Test 1, the force-based oscillation grows with k_f (Fig. 2): ") + yes(v.test1_force_grows) +
          ". p2p in the hold at k_f = 100, 200, 300 N/m: " + p2ps(t.test1_force) + ".\n";
    md += std::string("- Test 1, the haptic constraint stays steady (Fig. 3): ") + yes(v.test1_constraint_steady) +
          ". " + p2ps(t.test1_constraint) + ".\n";
    std::snprintf(buf, sizeof buf,
                  "- How far test 1 tells the couplings apart: the force-based p2p is %.3gx the constraint's at k_f = "
                  "300 N/m%s.\n",
                  v.test1_ratio,
                  t.test1_force[0].metrics.p2p_force_N <= t.test1_constraint[0].metrics.p2p_force_N
                      ? "; at 100 N/m the constraint's is as large or larger"
                      : "");
    md += buf;
    md += std::string("- Test 2, the force-based oscillation grows as the stiffness falls (Fig. 4): ") +
          yes(v.test2_force_grows) + ". p2p at k = 0.5, 0.4, 0.3: " + p2ps(t.test2_force) + ".\n";
    md += std::string("- Test 2, the haptic constraint stays steady (Fig. 5): ") + yes(v.test2_constraint_steady) + ". " +
          p2ps(t.test2_constraint) + ".\n";
    std::snprintf(buf, sizeof buf, "- How far test 2 tells them apart: %.3gx at k = 0.3.\n", v.test2_ratio);
    md += buf;
    std::snprintf(buf, sizeof buf,
                  "- \"stable\": p2p force in the hold within %.0f %% of its mean (or 1 mN); \"chatter\": more; \"diverged\": "
                  "the proxy or a particle left the frame (the rest bounds grown by 15 mm), a value was not finite, or the "
                  "proxy popped through: no p2p is quoted for it.\n",
                  100.0 * kChatterFraction);
    md += buf;
    return md;
}

}  // namespace oph::haptics
