// The conventional force-based coupling (method.md section 4a): the rendered force's
// reaction -F_user acts on the particles bound to the contact, explicitly, in the next
// step's prediction (from the latest tick's proxy). With a mass scale s
// (CouplingDesc::force_mass_scale) the force applied is -F / s: the prediction
// v += h f / m then moves the particle as if it were s times heavier. With a 6-DOF tool each
// contact's share of the force acts at its own point, so the object also feels the torque.
#include "haptics/coupling/coupling.hpp"

#include "haptics/proxy/contact_binding.hpp"

namespace oph::haptics {

namespace {

class ForceBasedCoupling final : public Coupling {
public:
    explicit ForceBasedCoupling(const Model& model)
        : force_N_(static_cast<std::size_t>(model.num_particles()), Vec3::Zero()) {}

    void prepare(const Model& model, const CouplingDesc& desc, const ContactMessage& m, StepInput& in) override {
        for (Vec3& f : force_N_) f.setZero();
        if (!m.contact) return;
        const double share = 1.0 / desc.force_mass_scale;  // 1 / s
        if (m.tool_contacts == 0) {
            add_reaction(model, m.triangle, m.barycentric, share * m.force_N);
        } else {  // a tool: each contact's share of the force on the user, at its own point
            for (int i = 0; i < m.tool_contacts; ++i) {
                const ToolContactShare& c = m.tool[static_cast<std::size_t>(i)];
                add_reaction(model, c.triangle, c.barycentric, share * c.force_N);
            }
        }
        in.external_force_N = force_N_;
    }

private:
    // -F at a surface point, split over the particles that skin it by their weights
    void add_reaction(const Model& model, int triangle, const Vec3& barycentric, const Vec3& force_on_user_N) {
        const ContactBinding b = bind_contact(model, triangle, barycentric);
        for (int k = 0; k < b.count; ++k)
            force_N_[static_cast<std::size_t>(b.particle[k])] -= b.weight[k] * force_on_user_N;  // N
    }
    std::vector<Vec3> force_N_;  ///< per particle (N), sized once
};

}  // namespace

std::unique_ptr<Coupling> make_force_based_coupling(const Model& model) {
    return std::make_unique<ForceBasedCoupling>(model);
}

}  // namespace oph::haptics
