#include "haptics/coupling/coupling.hpp"

#include <stdexcept>

namespace oph::haptics {

const std::vector<CouplingKindInfo>& coupling_table() {
    using K = CouplingDesc::Kind;
    static const std::vector<CouplingKindInfo> rows{
        {K::None, "none", "none", false, make_no_coupling},
        {K::ForceBased, "force", "force-based", false, make_force_based_coupling},
        {K::HapticConstraint, "constraint", "haptic constraint", true, make_haptic_constraint_coupling},
        {K::Xpbd, "xpbd", "XPBD", false, make_xpbd_coupling},
    };
    return rows;
}

const CouplingKindInfo& coupling_info(CouplingDesc::Kind kind) {
    for (const CouplingKindInfo& row : coupling_table())
        if (row.kind == kind) return row;
    throw std::logic_error("coupling kind " + std::to_string(static_cast<int>(kind)) + " has no table row");
}

const CouplingKindInfo* find_coupling(std::string_view key) {
    for (const CouplingKindInfo& row : coupling_table())
        if (key == row.key) return &row;
    return nullptr;
}

std::string coupling_keys_text() {
    std::string s;
    for (const CouplingKindInfo& row : coupling_table()) s += (s.empty() ? "'" : ", '") + std::string(row.key) + "'";
    return s;
}

CouplingDesc::Kind coupling_kind_of(std::string_view key) {
    if (const CouplingKindInfo* row = find_coupling(key)) return row->kind;
    throw std::invalid_argument("coupling = '" + std::string(key) + "': expected one of " + coupling_keys_text());
}

CouplingSet::CouplingSet(const Model& model) {
    const auto& rows = coupling_table();
    couplings_.resize(rows.size());
    for (const CouplingKindInfo& row : rows) couplings_[static_cast<std::size_t>(row.kind)] = row.make(model);
}

}  // namespace oph::haptics

namespace oph {

const char* to_string(CouplingDesc::Kind kind) { return haptics::coupling_info(kind).key; }

}  // namespace oph
