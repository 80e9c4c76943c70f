// What accuracy costs, shown live (issue 7): an estimate of the current step time, the
// constraint residual and the error against a reference, from a copy of the live model and
// state. For the app's UI thread, a few times per second; never from the 1 kHz loop or a
// physics step (it copies the model, allocates and takes milliseconds).
//
// From the same state it takes one step at the live solver settings and one at reference
// settings (many substeps and iterations, double precision like every engine step), with
// the live coupling applied to both, and compares them:
//   step_time_us     median over `timing_repeats` live steps (the OP step with the
//                    coupling, no blend), each from the same copied state;
//   residual_m       shape_matching_residual (app/study/metrics.hpp) after the live step;
//   vertex_*_mm      blended surface after the live step vs after the reference step;
//   force_err_N      |F_live - F_ref|, F = clamp(k_f (l - u)) with l the contact point
//                    carried by each stepped surface plus the proxy's offset (the proxy
//                    settling on the deformed surface, method.md section 4b); 0 off contact.
// The one-step difference is a local error (what one step at the live settings loses
// against the converged step); the study (op-haptics-cli study) measures whole runs.
//
//   oph::study::AccuracyProbe probe;                       // once, in the UI
//   oph::study::ProbeContact c{coupling_desc, last_contact_message};
//   const auto e = probe.measure(object.model, object.state, object.model.solver, c);
//   ImGui::Text("%.0f us  residual %.3g mm  force err %.3g N", e.step_time_us,
//               1e3 * e.residual_m, e.force_err_N);
#pragma once

#include <optional>

#include "engine/blend.hpp"
#include "engine/world.hpp"
#include "haptics/coupling/haptic_constraint.hpp"
#include "haptics/session/session.hpp"

namespace oph::study {

struct ProbeSettings {
    int reference_iterations = 64;  ///< n_s of the reference step
    int reference_substeps = 16;    ///< substeps of the reference step
    int timing_repeats = 3;         ///< live steps timed; their median is reported
};

/// What the user is touching: the coupling in use and the haptic side's latest contact
/// message. Default: no coupling, no contact.
struct ProbeContact {
    CouplingDesc coupling;            ///< kind None: the model steps untouched
    haptics::ContactMessage contact;  ///< contact.contact false: not touching
};

struct AccuracyEstimate {
    double step_time_us = 0.0;            ///< median live step (µs of the probing thread's CPU time)
    double reference_step_time_us = 0.0;  ///< one reference step (µs of CPU time)
    double residual_m = 0.0;              ///< after the live step (m)
    double reference_residual_m = 0.0;    ///< after the reference step (m)
    double vertex_rms_mm = 0.0;           ///< live vs reference surface (mm)
    double vertex_max_mm = 0.0;
    bool in_contact = false;              ///< a coupling acted on both steps
    Vec3 force_N = Vec3::Zero();          ///< device force after the live step
    Vec3 reference_force_N = Vec3::Zero();
    double force_err_N = 0.0;             ///< |force_N - reference_force_N|
};

class AccuracyProbe {
public:
    /// Throws std::invalid_argument naming the field for iterations or substeps < 1 or
    /// timing_repeats outside [1, 100].
    explicit AccuracyProbe(ProbeSettings settings = {});

    /// One estimate from a copy of `state` (nothing given is changed). `live` are the
    /// settings to estimate (usually model.solver); throws ModelError naming the field when
    /// they are invalid, std::invalid_argument when the state does not fit the model or the
    /// contact's triangle is not one of the model's.
    AccuracyEstimate measure(const Model& model, const State& state, const SolverSettings& live,
                             const ProbeContact& contact = {});
    /// The same for a world object at its own solver settings.
    AccuracyEstimate measure(const WorldObject& object, const ProbeContact& contact = {}) {
        return measure(object.model, object.state, object.model.solver, contact);
    }

    const ProbeSettings& settings() const { return settings_; }

private:
    /// A private copy that steps: reused between calls so repeated measures reallocate
    /// little.
    struct Copy {
        Model model;
        State state;
        Workspace workspace;
        Surface surface;
        std::optional<haptics::CouplingSet> couplings;  ///< every kind, for this copy's model
        int couplings_particles = -1;
    };
    /// Steps `copy` from `state` at `solver` with the contact's coupling; returns µs.
    double step_copy(Copy& copy, const Model& model, const State& state, const SolverSettings& solver,
                     const ProbeContact& contact);
    /// The device force after the copy's step (zero without a coupling in contact).
    Vec3 force_after(const Copy& copy, const ProbeContact& contact) const;

    ProbeSettings settings_;
    Copy live_, reference_;
};

}  // namespace oph::study
