// Records haptic ticks to a tick log (haptics/record/tick_log.hpp) from the 1 kHz loop
// without I/O there: on_tick() decimates to the log's rate and copies the record into a
// lock-free ring (haptics/rt/spsc_ring.hpp); a writer thread of normal priority drains the
// ring every few milliseconds, formats the rows and writes them, flushing about every
// 100 ms. A tick that finds the ring full is dropped and counted, never waited for; each row
// carries the drops before it. close() drains what is left, flushes, fsyncs, closes and
// writes the sidecar (temporary file, fsync, rename), and says what went wrong if anything
// did: the file cannot be opened (at construction, before the run starts), a write failed
// (a full disk: the first error is kept, rows after it are counted as lost).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>

#include "haptics/record/tick_log.hpp"
#include "haptics/rt/spsc_ring.hpp"
#include "haptics/session/session.hpp"

namespace oph::haptics {

/// What a closed log holds.
struct TickLogSummary {
    std::string csv_path, sidecar_path;
    std::uint64_t rows = 0;           ///< rows written
    std::uint64_t dropped_ticks = 0;  ///< ticks the full ring refused
};

/// One slot of a TickLogWriter's ring: the record, its index among the kept ticks and the
/// drops before it.
struct QueuedTick {
    TickRecord record;
    std::uint64_t index = 0;
    std::uint64_t dropped_before = 0;
};

class TickLogWriter final : public TickSink {
public:
    /// Opens `csv_path` for writing (truncating it) and writes the header; starts the writer.
    /// std::runtime_error "cannot write tick log 'PATH': REASON" when it cannot; a
    /// std::invalid_argument naming the field for meta.rate_hz outside (0, haptic_rate_hz] or
    /// a ring capacity that is not a power of two. The default ring holds 16 s at 1 kHz.
    /// `lossless`: a full ring makes on_tick() wait (yielding) for the writer instead of
    /// dropping: for lockstep runs, where no real-time loop is waiting and the log must be
    /// whole to be replayed. Never in a real-time loop.
    TickLogWriter(std::string csv_path, TickLogMeta meta, bool lossless = false, std::size_t ring_capacity = 16384);
    /// Closes the log if close() was not called (errors are then lost: call close()).
    ~TickLogWriter() override;
    TickLogWriter(const TickLogWriter&) = delete;
    TickLogWriter& operator=(const TickLogWriter&) = delete;

    /// The producer side, on the ticking thread: keeps one tick in every haptic_rate/rate_hz
    /// (a phase accumulator, so any rate works), then one ring push. No allocation, lock or I/O.
    void on_tick(const TickRecord& record) noexcept override;

    /// Ticks dropped so far because the ring was full (any thread).
    std::uint64_t dropped_ticks() const { return ring_.dropped(); }

    /// Stops the writer after it has written every queued row, flushes, fsyncs and closes the
    /// CSV, then writes the sidecar. std::runtime_error naming the file and the error when a
    /// write failed at any point. Call once, after the ticking has stopped.
    TickLogSummary close();

private:
    void run_writer();
    std::size_t drain();  // rows written by this call
    void note_error(const char* what);

    std::string csv_path_;
    TickLogMeta meta_;
    SpscRing<QueuedTick> ring_;
    bool lossless_ = false;
    double keep_per_tick_ = 1.0;   // rate_hz / haptic_rate_hz
    double phase_ = 0.0;           // set so that the first tick is kept
    std::uint64_t kept_ = 0;       // ticks kept by the decimation (ticking thread)
    QueuedTick slot_;              // built here, copied into the ring (ticking thread)
    std::FILE* file_ = nullptr;
    std::uint64_t rows_ = 0;                     // writer thread
    std::string error_;                          // writer thread until joined
    std::atomic<bool> stop_{false};
    std::atomic<bool> writer_running_{false};  // the constructor waits for it
    bool closed_ = false;
    std::thread writer_;
};

}  // namespace oph::haptics
