#include "app/experiment/paper_sensitivity.hpp"

#include <cmath>

#include "app/experiment/parallel_for.hpp"


namespace oph::haptics {

double divergence_gain(double k) { return (4.0 - 3.0 * k) / (1.0 - k); }

HapticScene sensitivity_scene(const HapticScene& box, double mass_scale, double dt_s) {
    HapticScene s = box;
    s.coupling.force_mass_scale = mass_scale;
    for (ObjectDesc& o : s.objects) o.solver.dt_s = dt_s;
    // a scripted press: the coupling alone, as method.md 6.1 analyses it
    s.device.kind = "trajectory";
    return s;
}

SensitivityRow sensitivity_row(const HapticScene& box, double mass_scale, double dt_s, const PressSpec& base) {
    SensitivityRow row;
    row.mass_scale = mass_scale;
    row.dt_s = dt_s;
    const HapticScene scene = sensitivity_scene(box, mass_scale, dt_s);
    const World world = make_haptic_world(scene, true);
    const WorldObject& o = world.objects.front();
    row.m_eff_kg = force_effective_mass_kg(o, base.press_point_m.value_or(top_of(o.model)), mass_scale);
    row.loop_gain = loop_gain(kPaperKf[2], dt_s, row.m_eff_kg);
    for (std::size_t k = 0; k < kPaperKf.size(); ++k) row.ids[k] = identify_k_c(scene, kPaperKf[k], kPaperKc[k], base);
    row.K_N_per_m = row.ids[0].object_stiffness_N_per_m();
    return row;
}

std::vector<SensitivityRow> sensitivity_study(const HapticScene& box, const std::vector<double>& mass_scales,
                                              const std::vector<double>& dts_s, const PressSpec& base, int threads) {
    std::vector<SensitivityRow> rows(mass_scales.size() * dts_s.size());
    parallel_for(rows.size(), threads, [&](std::size_t i) {
        rows[i] = sensitivity_row(box, mass_scales[i / dts_s.size()], dts_s[i % dts_s.size()], base);
    });
    return rows;
}

}  // namespace oph::haptics
