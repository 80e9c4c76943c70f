#include "app/core/probe_worker.hpp"

#include <algorithm>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <utility>

namespace oph::app {

study::ProbeSettings probe_reference(const SolverSettings& live) {
    study::ProbeSettings s;
    s.reference_iterations = std::max(64, 2 * live.iterations);
    s.reference_substeps = std::max(16, 2 * live.substeps);
    s.timing_repeats = 3;
    return s;
}

study::AccuracyEstimate ProbeRunner::measure(const ProbeJob& job, study::ProbeSettings& reference_out) {
    const study::ProbeSettings want = probe_reference(job.live);
    if (!probe_ || probe_->settings().reference_iterations != want.reference_iterations ||
        probe_->settings().reference_substeps != want.reference_substeps)
        probe_ = std::make_unique<study::AccuracyProbe>(want);
    reference_out = want;
    return probe_->measure(job.model, job.state, job.live, job.contact);
}

ProbeWorker::ProbeWorker() : thread_([this] { run(); }) {}

ProbeWorker::~ProbeWorker() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
}

bool ProbeWorker::submit(ProbeJob& job) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (has_job_ || busy_) return false;
        std::swap(job_, job);
        has_job_ = true;
    }
    wake_.notify_one();
    return true;
}

void ProbeWorker::run() {
    // the lowest priority: the haptic and physics threads and the UI come first (Linux: a
    // thread's nice value is its own; failing to lower it is harmless)
    (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
    ProbeJob job;
    for (;;) {
        {
            std::unique_lock<std::mutex> lock(mutex_);
            wake_.wait(lock, [this] { return stop_ || has_job_; });
            if (stop_) return;
            std::swap(job, job_);
            has_job_ = false;
            busy_ = true;
        }
        ProbeResult& r = out_.write_buffer();
        try {
            r.estimate = runner_.measure(job, r.reference);
            r.job = ++jobs_;
            r.generation = job.generation;
            out_.publish();
        } catch (const std::exception&) {
            // a job that does not fit (a scene change in between): no estimate from it
        }
        std::lock_guard<std::mutex> lock(mutex_);
        busy_ = false;
    }
}

}  // namespace oph::app
