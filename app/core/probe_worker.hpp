// The live accuracy probe (issue 7, "Shown live") on its own low-priority worker thread, so
// the UI stays responsive while the reference step runs (tens of milliseconds on the bunny)
// and the 1 kHz loop never sees it. The UI thread hands over a job (a copy of the model,
// the latest state and contact, the live settings) under a mutex only the UI and the worker
// take; the worker publishes each estimate through a lock-free triple buffer, read by the UI.
//
// The reference is always finer than the live settings: at least twice the live n_s and
// substeps, and never below 64 x 16 (probe_reference()).
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "app/study/accuracy_probe.hpp"
#include "haptics/rt/triple_buffer.hpp"

namespace oph::app {

/// The reference for `live`: n_s = max(64, 2 live n_s), substeps = max(16, 2 live substeps).
study::ProbeSettings probe_reference(const SolverSettings& live);

struct ProbeJob {
    long generation = 0;  ///< the AppCore's load count: a result for an older model is dropped
    Model model;
    State state;
    SolverSettings live;
    study::ProbeContact contact;
};

struct ProbeResult {
    long job = 0;                       ///< 0: no estimate yet; else the job's number
    long generation = 0;                ///< the job's ProbeJob::generation
    study::AccuracyEstimate estimate;
    study::ProbeSettings reference;     ///< what the estimate was measured against
};

/// One estimate at a time on the caller's thread, with probe_reference() (the lockstep
/// runtime and the worker both use it).
class ProbeRunner {
public:
    study::AccuracyEstimate measure(const ProbeJob& job, study::ProbeSettings& reference_out);

private:
    std::unique_ptr<study::AccuracyProbe> probe_;  ///< rebuilt when the reference changes
};

class ProbeWorker {
public:
    ProbeWorker();   ///< starts the thread (nice 19 where the system allows it)
    ~ProbeWorker();  ///< stops and joins it
    ProbeWorker(const ProbeWorker&) = delete;
    ProbeWorker& operator=(const ProbeWorker&) = delete;

    /// Hands `job` over (moved) unless one is still waiting or running: returns false then,
    /// and the caller keeps its job for the next try. Never blocks on a running estimate.
    bool submit(ProbeJob& job);
    /// The latest published estimate (lock-free; the UI thread only).
    const ProbeResult& latest() { return out_.read(); }

private:
    void run();

    std::mutex mutex_;  ///< guards job_, has_job_, busy_, stop_ (UI thread and worker only)
    std::condition_variable wake_;
    ProbeJob job_;
    bool has_job_ = false;
    bool busy_ = false;
    bool stop_ = false;
    long jobs_ = 0;
    haptics::TripleBuffer<ProbeResult> out_;
    ProbeRunner runner_;  ///< the worker's own
    std::thread thread_;  ///< last: starts after everything above exists
};

}  // namespace oph::app
