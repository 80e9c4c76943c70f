// The kind "none": the object is touched by the proxy but not pushed (a free look).
#include "haptics/coupling/coupling.hpp"

namespace oph::haptics {

namespace {

class NoCoupling final : public Coupling {
public:
    void prepare(const Model&, const CouplingDesc&, const ContactMessage&, StepInput&) override {}
};

}  // namespace

std::unique_ptr<Coupling> make_no_coupling(const Model&) { return std::make_unique<NoCoupling>(); }

}  // namespace oph::haptics
