#include "haptics/record/tick_log_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

namespace oph::haptics {
namespace {

constexpr auto kDrainPeriod = std::chrono::milliseconds(5);
constexpr auto kFlushPeriod = std::chrono::milliseconds(100);
constexpr std::size_t kBatch = 256;  // records popped at a time

std::string errno_text() { return std::strerror(errno); }

/// Writes `text` to `path` by a temporary file, fsync and rename; "" or what failed.
std::string write_durably(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return "cannot write '" + tmp + "': " + errno_text();
    std::size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const std::string e = "cannot write '" + tmp + "': " + errno_text();
            ::close(fd);
            ::unlink(tmp.c_str());
            return e;
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        const std::string e = "cannot sync '" + tmp + "': " + errno_text();
        ::unlink(tmp.c_str());
        return e;
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) return "cannot rename '" + tmp + "' to '" + path + "': " + errno_text();
    return "";
}

}  // namespace

TickLogWriter::TickLogWriter(std::string csv_path, TickLogMeta meta, bool lossless, std::size_t ring_capacity)
    : csv_path_(std::move(csv_path)), meta_(std::move(meta)), ring_(ring_capacity), lossless_(lossless) {
    if (!(meta_.haptic_rate_hz > 0) || !std::isfinite(meta_.haptic_rate_hz))
        throw std::invalid_argument("tick log: haptic_rate_hz = " + std::to_string(meta_.haptic_rate_hz) +
                                    ": expected a positive rate");
    if (!(meta_.rate_hz > 0) || !(meta_.rate_hz <= meta_.haptic_rate_hz))
        throw std::invalid_argument("tick log '" + csv_path_ + "': record rate_hz = " + std::to_string(meta_.rate_hz) +
                                    ": expected (0, " + std::to_string(meta_.haptic_rate_hz) + "], the haptic rate");
    keep_per_tick_ = meta_.rate_hz / meta_.haptic_rate_hz;
    phase_ = 1.0 - keep_per_tick_;  // the first tick brings it to 1: kept
    file_ = std::fopen(csv_path_.c_str(), "w");
    if (!file_) throw std::runtime_error("cannot write tick log '" + csv_path_ + "': " + errno_text());
    const std::string header = tick_log_header();
    if (std::fwrite(header.data(), 1, header.size(), file_) != header.size() || std::fflush(file_) != 0) {
        const std::string e = errno_text();
        std::fclose(file_);
        file_ = nullptr;
        throw std::runtime_error("cannot write tick log '" + csv_path_ + "': " + e);
    }
    writer_ = std::thread([this] { run_writer(); });
    // the thread's start-up (which allocates) is over before the first tick
    while (!writer_running_.load(std::memory_order_acquire)) std::this_thread::yield();
}

TickLogWriter::~TickLogWriter() {
    if (closed_) return;
    try {
        (void)close();
    } catch (const std::exception&) {
        // the caller did not ask: close() is where errors are reported
    }
}

void TickLogWriter::on_tick(const TickRecord& record) noexcept {
    phase_ += keep_per_tick_;
    if (phase_ < 1.0 - 1e-9) return;
    phase_ -= 1.0;
    slot_.record = record;
    slot_.index = kept_++;
    slot_.dropped_before = ring_.dropped();
    if (lossless_)
        while (ring_.full()) std::this_thread::yield();  // lockstep only: the writer catches up
    (void)ring_.try_push(slot_);  // full: dropped and counted by the ring
}

void TickLogWriter::note_error(const char* what) {
    if (error_.empty()) error_ = std::string(what) + " tick log '" + csv_path_ + "': " + errno_text();
}

std::size_t TickLogWriter::drain() {
    std::array<QueuedTick, kBatch> batch;
    std::array<char, kMaxTickRowBytes> row{};
    std::size_t written = 0;
    for (std::size_t n = ring_.pop(batch); n > 0; n = ring_.pop(batch)) {
        for (std::size_t k = 0; k < n; ++k) {
            const QueuedTick& q = batch[k];
            const std::size_t len = format_tick_row(q.record, q.index, q.dropped_before, row);
            if (error_.empty() && std::fwrite(row.data(), 1, len, file_) != len) note_error("cannot write");
            ++rows_;
            ++written;
        }
    }
    return written;
}

void TickLogWriter::run_writer() {
    writer_running_.store(true, std::memory_order_release);
    auto last_flush = std::chrono::steady_clock::now();
    while (!stop_.load(std::memory_order_acquire)) {
        drain();
        const auto now = std::chrono::steady_clock::now();
        if (now - last_flush >= kFlushPeriod) {
            if (error_.empty() && std::fflush(file_) != 0) note_error("cannot write");
            last_flush = now;
        }
        std::this_thread::sleep_for(kDrainPeriod);
    }
    drain();  // what the last ticks queued
}

TickLogSummary TickLogWriter::close() {
    if (closed_) throw std::logic_error("tick log '" + csv_path_ + "': close() called twice");
    closed_ = true;
    stop_.store(true, std::memory_order_release);
    writer_.join();
    if (error_.empty() && std::fflush(file_) != 0) note_error("cannot write");
    if (error_.empty() && ::fsync(::fileno(file_)) != 0) note_error("cannot sync");
    if (std::fclose(file_) != 0 && error_.empty()) note_error("cannot close");
    file_ = nullptr;
    TickLogSummary s;
    s.csv_path = csv_path_;
    s.sidecar_path = tick_log_sidecar_path(csv_path_);
    s.rows = rows_;
    s.dropped_ticks = ring_.dropped();
    if (!error_.empty())
        throw std::runtime_error(error_ + " (" + std::to_string(rows_) + " rows were queued; the log is incomplete)");
    meta_.rows = s.rows;
    meta_.dropped_ticks = s.dropped_ticks;
    if (const std::string e = write_durably(s.sidecar_path, tick_log_sidecar_json(meta_)); !e.empty())
        throw std::runtime_error("tick log sidecar: " + e);
    return s;
}

}  // namespace oph::haptics
