// A scene's [coupling] table: the kind by its table key, then the settings every kind reads.
#include "haptics/coupling/coupling.hpp"

#include <algorithm>

#include "engine/scene_reader.hpp"

namespace oph::haptics {

namespace {

CouplingDesc::Kind read_kind(TableReader& r) {
    const auto v = r.string("kind");
    if (!v) return CouplingDesc::Kind::None;
    if (const CouplingKindInfo* row = find_coupling(*v)) return row->kind;
    std::vector<std::string> keys;
    for (const CouplingKindInfo& row : coupling_table()) keys.emplace_back(row.key);
    std::string msg = "expected one of";
    for (const std::string& k : keys) msg += " '" + k + "'";
    if (const std::string c = closest(*v, keys); !c.empty()) msg += " (did you mean '" + c + "'?)";
    r.fail("kind", msg);
}

}  // namespace

CouplingDesc read_coupling_table(TableReader& r) {
    CouplingDesc c;
    c.kind = read_kind(r);
    const std::pair<const char*, double*> numbers[] = {
        {"k_f_N_per_m", &c.k_f_N_per_m}, {"b_f_Ns_per_m", &c.b_f_Ns_per_m}, {"k_c", &c.k_c}, {"k_r", &c.k_r},
        {"proxy_radius_m", &c.proxy_radius_m}, {"friction_static", &c.friction_static},
        {"friction_dynamic", &c.friction_dynamic}, {"max_force_N", &c.max_force_N},
        {"force_mass_scale", &c.force_mass_scale}, {"k_t_Nm_per_rad", &c.k_t_Nm_per_rad},
        {"b_t_Nms_per_rad", &c.b_t_Nms_per_rad}, {"max_torque_Nm", &c.max_torque_Nm}};
    std::vector<std::string> given;
    for (const auto& [key, field] : numbers)
        if (const auto v = r.number(key)) {
            *field = *v;
            given.push_back(key);
        }
    c.force_shading = r.boolean("force_shading").value_or(false);
    r.require_range("k_f_N_per_m", c.k_f_N_per_m, 0.0, 1e6, true);
    r.require_range("b_f_Ns_per_m", c.b_f_Ns_per_m, 0.0, 1e4);
    r.require_range("k_c", c.k_c, 0.0, 1.0);
    r.require_range("k_r", c.k_r, 0.0, 1.0);
    r.require_range("proxy_radius_m", c.proxy_radius_m, 0.0, 0.1, true);
    r.require_range("friction_static", c.friction_static, 0.0, 10.0);
    r.require_range("friction_dynamic", c.friction_dynamic, 0.0, 10.0);
    r.require_range("max_force_N", c.max_force_N, 0.0, 1e3, true);
    r.require_range("force_mass_scale", c.force_mass_scale, 0.0, 1e6, true);
    r.require_range("k_t_Nm_per_rad", c.k_t_Nm_per_rad, 0.0, 1e3, true);
    r.require_range("b_t_Nms_per_rad", c.b_t_Nms_per_rad, 0.0, 1e2);
    r.require_range("max_torque_Nm", c.max_torque_Nm, 0.0, 10.0, true);
    if (c.friction_dynamic > c.friction_static)
        r.fail("friction_dynamic", "conflicts with friction_static = " + std::to_string(c.friction_static) +
                                       " (the dynamic coefficient cannot exceed the static one)");
    const CouplingKindInfo& row = coupling_info(c.kind);
    const bool has_kc = std::find(given.begin(), given.end(), "k_c") != given.end();
    if (has_kc && !row.uses_k_c)
        r.fail("k_c", std::string("conflicts with coupling.kind = '") + row.key +
                          "' (k_c is the haptic constraint's stiffness; xpbd and force use k_f_N_per_m)");
    if (c.kind == CouplingDesc::Kind::None && !given.empty())
        r.fail(given.front(), "conflicts with coupling.kind = 'none' (nothing is coupled)");
    r.finish();
    return c;
}

}  // namespace oph::haptics
