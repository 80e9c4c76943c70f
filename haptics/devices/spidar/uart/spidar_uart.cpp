#include "haptics/devices/spidar/uart/spidar_uart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <thread>

namespace oph::haptics {
namespace {

using Clock = std::chrono::steady_clock;

long micros_since(Clock::time_point t0) {
    return static_cast<long>(std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count());
}

/// Wire time of one byte at 2 Mbit/s, 8N1: 10 bits = 5 us.
constexpr long kByteTime_us = 10L * 1000000L / SerialPort::kBaud;

/// Zeros before the SET_CMDLEN packets: longer than any command (85 bytes), so a board left
/// inside a partial packet (a reconnect mid-packet) finishes it before the negotiation.
constexpr int kNegotiationLeadingZeros = 85;

constexpr int kCurrentCommandLength = uart::kB5mCommandLength[uart::kCurrent];  // 17
constexpr int kCurrentReplyLength = uart::kB5mReplyLength[uart::kCurrent];      // 41
constexpr int kCurrentPadding = uart::padding_after(kCurrentCommandLength, kCurrentReplyLength);  // 44

std::runtime_error lost_during(const std::string& port, const char* what) {
    return std::runtime_error("serial port '" + port + "' went away during " + what);
}

}  // namespace

std::string SpidarBoardInfo::summary() const {
    char buf[256];
    if (known) {
        char reported[48] = "";
        if (n_current != known->currents) std::snprintf(reported, sizeof reported, " (board reports %d)", n_current);
        std::snprintf(buf, sizeof buf, "id %d: %s (model %d), %d motors, %d currents%s, %d forces%s", id, known->name,
                      model, known->motors, known->currents, reported, known->forces,
                      supported() ? "" : " [no verified packet lengths: not supported by this driver]");
    } else {
        std::snprintf(buf, sizeof buf,
                      "id %d: model %d (unknown to this driver), reports %d motors, %d currents, %d forces", id, model,
                      n_motor, n_current, n_force);
    }
    return buf;
}

std::vector<SpidarBoardInfo> probe_spidar_boards(SerialPort& port, long timeout_us) {
    std::vector<SpidarBoardInfo> found;
    port.discard_input();
    for (int id = 0; id < uart::kMaxBoards; ++id) {
        std::array<std::uint8_t, uart::kProbeLeadingZeros + 1 + uart::kProbeTrailingZeros> probe{};
        probe[uart::kProbeLeadingZeros] = uart::header(uart::kBoardInfo, id);
        if (port.write_all(probe, 20000) != static_cast<long>(probe.size()))
            throw std::runtime_error("cannot write the BOARD_INFO probe for board id " + std::to_string(id) +
                                     (port.is_open() ? " (output timed out)" : " (port went away)"));
        // Collect bytes until the echoed header and its six fields are in, or the time is up.
        std::array<std::uint8_t, 256> in{};
        std::size_t n = 0;
        const auto t0 = Clock::now();
        const std::uint8_t* reply = nullptr;
        while (!reply) {
            const long left = timeout_us - micros_since(t0);
            if (left <= 0 || n == in.size()) break;
            const long got = port.read_some(std::span(in).subspan(n), left);
            if (got < 0) throw std::runtime_error("the serial port went away while probing board id " + std::to_string(id));
            n += static_cast<std::size_t>(got);
            reply = find_board_info_reply(std::span(in).first(n), id);
        }
        if (!reply) continue;
        if (const auto b = decode_board_info(std::span<const std::uint8_t, uart::kBoardInfoReplyLength>(
                reply, uart::kBoardInfoReplyLength)))
            found.push_back(*b);
    }
    return found;
}

const std::uint8_t* find_board_info_reply(std::span<const std::uint8_t> bytes, int id) {
    const std::uint8_t want = uart::header(uart::kBoardInfo, id);
    for (std::size_t k = 0; k + uart::kBoardInfoReplyLength <= bytes.size(); ++k)
        if (bytes[k] == want) return bytes.data() + k;
    return nullptr;
}

std::optional<SpidarBoardInfo> decode_board_info(std::span<const std::uint8_t, uart::kBoardInfoReplyLength> reply) {
    SpidarBoardInfo b;
    b.id = uart::header_board(reply[0]);
    b.model = reply[1];
    b.n_target = reply[2];
    b.n_motor = reply[3];
    b.n_current = reply[4];
    b.n_force = reply[5];
    b.n_touch = reply[6];
    const int channels = b.n_motor + b.n_current + b.n_force;
    if (b.model <= 0 || channels <= 0 || channels >= 100) return std::nullopt;
    b.known = uart::find_model(b.model);
    return b;
}

std::int16_t SpidarUart::volts_to_digits(double volts) {
    if (!std::isfinite(volts)) return 0;
    const double d = std::clamp(volts * uart::kDigitsPerVolt, -double(uart::kMaxCurrentDigits),
                                double(uart::kMaxCurrentDigits));
    return static_cast<std::int16_t>(std::trunc(d));
}

SpidarUart::SpidarUart(SpidarUartOptions options) : options_(std::move(options)) {
    auto check = [](const char* field, long long v, long long lo, long long hi) {
        if (v < lo || v > hi)
            throw std::invalid_argument(std::string("SpidarUartOptions.") + field + " = " + std::to_string(v) +
                                        ": expected " + std::to_string(lo) + " to " + std::to_string(hi));
    };
    check("reply_timeout_us", options_.reply_timeout_us, 0, 100000);
    check("write_timeout_us", options_.write_timeout_us, 0, 100000);
    check("probe_timeout_us", options_.probe_timeout_us, 1, 10000000);
    check("reconnect_interval_ms", options_.reconnect_interval_ms, 0, 3600000);
    check("max_count_step", options_.max_count_step, 1, 32768);
    if (options_.port.empty()) throw std::invalid_argument("SpidarUartOptions.port is empty: name a serial port");
    reader_ = uart::ReplyReader(options_.max_count_step);
    port_ = SerialPort::open(options_.port);
    boards_ = probe_spidar_boards(port_, options_.probe_timeout_us);
    if (boards_.empty())
        throw std::runtime_error("no SPIDAR motor board answered on '" + options_.port +
                                 "' (probed board ids 0-7 with BOARD_INFO at 2000000 baud 8N1, " +
                                 std::to_string(options_.probe_timeout_us / 1000) + " ms each)");
    int counters = 0, currents = 0;
    for (const SpidarBoardInfo& info : boards_) {
        if (!info.supported())
            throw std::runtime_error("board " + info.summary() + " on '" + options_.port +
                                     "': this driver has verified packet lengths for the B5M (model 7) only");
        Board& b = board_[static_cast<std::size_t>(board_count_++)];
        b.id = static_cast<std::uint8_t>(info.id);
        // host table, not the reply (a B5M reports nCurrent 0); counters numbered board by board
        reader_.add_board(info.id, info.known->motors);
        b.currents = info.known->currents;
        b.first_current = currents;
        counters += info.known->motors;
        currents += b.currents;
    }
    motor_count_ = std::min(counters, currents);
    if (options_.reply_timeout_us == 0)  // auto: 600 us, plus the wire time of each further board's packets
        options_.reply_timeout_us =
            600 + (board_count_ - 1) * (kCurrentCommandLength + kCurrentPadding) * kByteTime_us;

    negotiate_lengths(port_);
    if (!port_.is_open()) throw lost_during(options_.port, "length negotiation");
    if (options_.encoder_mask) write_encoder_mask(port_);
    if (!port_.is_open()) throw lost_during(options_.port, "SET_PARAM");
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    port_.discard_input();  // nothing answers SET_CMDLEN: whatever came is noise

    // The first exchange at zero current reads the starting counts (the reference's Init).
    const std::array<double, kMaxChannels> zero{};
    build_current_packets(std::span(zero).first(static_cast<std::size_t>(motor_count_)));
    if (port_.write_all(std::span(tx_).first(tx_len_), options_.probe_timeout_us) != static_cast<long>(tx_len_))
        throw std::runtime_error("cannot write the first CI_CURRENT to '" + options_.port + "'");
    const auto t0 = Clock::now();
    while (!reader_.all_answered() && port_.is_open()) {
        const long left = options_.probe_timeout_us - micros_since(t0);
        if (left <= 0) break;
        pump(left);
    }
    if (!reader_.all_answered()) {
        std::string missing;
        for (int k = 0; k < board_count_; ++k)
            if (!reader_.answered(k))
                missing += (missing.empty() ? "" : ", ") + std::to_string(board_[static_cast<std::size_t>(k)].id);
        throw std::runtime_error("board id(s) " + missing + " on '" + options_.port +
                                 "' answered BOARD_INFO but not the first CI_CURRENT within " +
                                 std::to_string(options_.probe_timeout_us / 1000) + " ms");
    }
    stats_ = {};
    reader_.reset_stats();
    description_ = "SPIDAR UART on '" + options_.port + "' (2000000 baud), " + std::to_string(board_count_) +
                   (board_count_ == 1 ? " board" : " boards");
    for (const SpidarBoardInfo& info : boards_) description_ += "; " + info.summary();
    description_ += "; " + std::to_string(motor_count_) + " motors in all, reply timeout " +
                    std::to_string(options_.reply_timeout_us) + " us";
    reopener_ = std::thread([this] { run_reopener(); });
    // Wait until the thread runs: its start-up (the C library's and a sanitizer's bookkeeping,
    // which allocate) is over before the first exchange, never inside the loop's time.
    while (!reopener_running_.load(std::memory_order_acquire)) std::this_thread::yield();
}

SpidarUart::~SpidarUart() {
    if (!reopener_.joinable()) return;
    link_.store(kStopping, std::memory_order_release);
    link_.notify_all();
    reopener_.join();
}

void SpidarUart::negotiate_lengths(SerialPort& port) const {
    // Every board reads every SET_CMDLEN and files the table under the target id.
    std::size_t n = 0;
    std::array<std::uint8_t, kNegotiationLeadingZeros + uart::kMaxBoards * 13 + uart::kNegotiationTrailingZeros> pkt{};
    n += kNegotiationLeadingZeros;
    for (int k = 0; k < board_count_; ++k) {
        pkt[n++] = uart::header(uart::kSetCmdLen, board_[static_cast<std::size_t>(k)].id);
        for (std::uint8_t len : uart::kB5mCommandLength) pkt[n++] = len;
    }
    n += uart::kNegotiationTrailingZeros;
    (void)port.write_all(std::span(pkt).first(n), options_.write_timeout_us);
}

void SpidarUart::write_encoder_mask(SerialPort& port) const {
    constexpr int kLength = uart::kB5mCommandLength[uart::kSetParam];  // 34
    constexpr int kPadding = 5;  // no reply; the trailing zeros push the last bytes in
    std::array<std::uint8_t, uart::kMaxBoards * (kLength + kPadding)> pkt{};
    std::size_t n = 0;
    for (int k = 0; k < board_count_; ++k) {
        pkt[n] = uart::header(uart::kSetParam, board_[static_cast<std::size_t>(k)].id);
        pkt[n + 1] = uart::kParamEncoderFlags;
        uart::put_u32(&pkt[n + 2], *options_.encoder_mask);
        n += kLength + kPadding;
    }
    (void)port.write_all(std::span(pkt).first(n), options_.write_timeout_us);
}

void SpidarUart::build_current_packets(std::span<const double> motor_volts) {
    std::size_t n = 0;
    for (int k = 0; k < board_count_; ++k) {
        const Board& b = board_[static_cast<std::size_t>(k)];
        tx_[n++] = uart::header(uart::kCurrent, b.id);
        // The packet holds one slot per motor of the board; slot s drives D/A channel
        // first_current + s, so the volts are indexed by current channel, not motor index.
        for (int s = 0; s < uart::kB5mMotors; ++s) {
            const std::size_t channel = static_cast<std::size_t>(b.first_current + s);
            const double v = (s < b.currents && channel < motor_volts.size()) ? motor_volts[channel] : 0.0;
            uart::put_i16(&tx_[n], volts_to_digits(v));
            n += 2;
        }
        for (int z = 0; z < kCurrentPadding; ++z) tx_[n++] = 0;
    }
    tx_len_ = n;
}

long SpidarUart::pump(long timeout_us) {
    const long got = port_.read_some(reader_.room(), timeout_us);
    if (got < 0) {
        hand_over_lost_port();
        return 0;
    }
    reader_.received(static_cast<std::size_t>(got));
    return got;
}

// ---- the loop's side of a reconnect: two stores and a wake-up, no syscall of its own ------

void SpidarUart::hand_over_lost_port() {
    reader_.discard();
    spare_ = std::move(port_);  // spare_ is empty in kOpen: nothing to close; port_ is empty now
    link_.store(kLost, std::memory_order_release);
    link_.notify_one();  // a futex wake when the reopener waits; no lock
}

void SpidarUart::take_reopened_port() {
    if (link_.load(std::memory_order_acquire) != kReady) return;
    port_ = std::move(spare_);  // port_ is empty here: nothing to close
    reader_.discard();
    // A board that was power-cycled restarts its counters: take its next reply as it is.
    reader_.rebase_all();
    ++stats_.reconnects;
    link_.store(kOpen, std::memory_order_release);
}

// ---- the reopener thread ------------------------------------------------------------------

void SpidarUart::run_reopener() {
    const auto interval = std::chrono::milliseconds(std::max(options_.reconnect_interval_ms, 1));
    reopener_running_.store(true, std::memory_order_release);
    for (;;) {
        const int link = link_.load(std::memory_order_acquire);
        if (link == kStopping) return;
        if (link != kLost) {
            link_.wait(link, std::memory_order_acquire);
            continue;
        }
        spare_.close();  // the lost port, closed here: a tty close may wait for its driver
        // The first attempt waits too: a port that has just hung up may not be gone yet.
        if (!sleep_unless_stopping(interval)) return;
        if (!reopen_into_spare()) continue;
        int expected = kLost;  // fails only when the destructor has begun
        link_.compare_exchange_strong(expected, kReady, std::memory_order_acq_rel);
    }
}

bool SpidarUart::reopen_into_spare() {
    reopen_attempts_.fetch_add(1, std::memory_order_relaxed);
    const int err = spare_.try_open(options_.port.c_str());
    if (err != 0) {
        last_reopen_error_.store(err, std::memory_order_relaxed);
        return false;
    }
    negotiate_lengths(spare_);
    if (spare_.is_open() && options_.encoder_mask) write_encoder_mask(spare_);
    // nothing answers SET_CMDLEN or SET_PARAM: whatever comes in the next 2 ms is noise
    if (spare_.is_open() && !sleep_unless_stopping(std::chrono::milliseconds(2))) return false;
    if (!spare_.is_open()) {
        last_reopen_error_.store(EIO, std::memory_order_relaxed);  // gone again mid-negotiation
        return false;
    }
    spare_.discard_input();
    last_reopen_error_.store(0, std::memory_order_relaxed);
    return true;
}

bool SpidarUart::sleep_unless_stopping(std::chrono::milliseconds duration) const {
    // in slices, so the destructor never waits long for a reopener asleep between attempts
    constexpr auto kSlice = std::chrono::milliseconds(10);
    const auto end = Clock::now() + duration;
    for (auto now = Clock::now(); now < end; now = Clock::now()) {
        if (link_.load(std::memory_order_acquire) == kStopping) return false;
        std::this_thread::sleep_for(std::min<Clock::duration>(end - now, kSlice));
    }
    return link_.load(std::memory_order_acquire) != kStopping;
}

void SpidarUart::drain_previous_tick() {
    // Late replies of the previous tick; whatever is still incomplete now is broken (a short
    // reply, garbage): drop it rather than misparse it with this tick's bytes.
    while (port_.is_open() && pump(0) > 0) {
    }
    reader_.drop_partial();
}

bool SpidarUart::exchange(std::span<const double> motor_volts, std::span<std::int32_t> counts) {
    ++stats_.exchanges;
    if (!port_.is_open()) take_reopened_port();  // no device until the reopener has one ready
    bool sent = false;
    // A reply of the previous tick that came after its budget (steady USB latency) is news
    // too: this tick reports it, so a board ~1 ms late never freezes the pose.
    std::array<bool, uart::kMaxBoards> late{};
    reader_.clear_answered();
    if (port_.is_open()) drain_previous_tick();
    for (int k = 0; k < board_count_; ++k) late[static_cast<std::size_t>(k)] = reader_.answered(k);
    reader_.clear_answered();
    if (port_.is_open()) {
        // One CI_CURRENT per board, back to back with their padding.
        build_current_packets(motor_volts);
        const long w = port_.write_all(std::span(tx_).first(tx_len_), options_.write_timeout_us);
        if (w < 0) hand_over_lost_port();
        sent = w == static_cast<long>(tx_len_);
        // The replies, within the tick's budget.
        const auto t0 = Clock::now();
        while (sent && port_.is_open() && !reader_.all_answered()) {
            const long left = options_.reply_timeout_us - micros_since(t0);
            if (left <= 0) break;
            pump(left);
        }
    }
    bool ok = sent;
    for (int k = 0; k < board_count_; ++k) {
        if (!reader_.answered(k) && !late[static_cast<std::size_t>(k)]) {
            reader_.missed(k);
            ok = false;
        }
    }
    const std::size_t n = std::min(counts.size(), static_cast<std::size_t>(motor_count_));
    for (std::size_t i = 0; i < n; ++i) counts[i] = reader_.count(static_cast<int>(i));
    if (!ok) ++stats_.dropped_replies;
    stats_.resyncs = reader_.resyncs();
    return ok;
}

}  // namespace oph::haptics
