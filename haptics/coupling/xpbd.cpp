// The XPBD coupling (method.md section 4c): C = n·(l - u) with compliance 1/k_f, projected
// inside the loop (project_xpbd_coupling in haptic_constraint.hpp).
#include "haptics/coupling/haptic_constraint.hpp"

namespace oph::haptics {

std::unique_ptr<Coupling> make_xpbd_coupling(const Model&) {
    return std::make_unique<ConstraintCoupling>(CouplingConstraint::Kind::Xpbd);
}

}  // namespace oph::haptics
