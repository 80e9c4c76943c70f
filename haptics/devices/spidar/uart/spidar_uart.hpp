// The Linux driver for the SPIDAR-G6's UART motor boards (StuffedV3 "B5M", the X5R's board),
// after shared/docs/spidar-uart.md. It implements SpidarIo: each 1 kHz tick sends one
// CI_CURRENT packet per board and reads one reply per board, within a bounded wait.
//
// What it does, and what it does differently from the Windows reference driver:
//   - enumeration probes ids 0..7, checks the echoed header, and builds each board from the
//     host's model table; an unknown or unsupported model is an error naming it (no NULL);
//   - command-length negotiation sends every board's table (SET_CMDLEN), no reply expected;
//   - volts -> SDEC digits: trunc(V x 4096 / 3.3) clamped to +-1024 (100 % duty), not +-4095;
//   - currents are indexed by global D/A (current) channel, counts by global counter channel,
//     numbered board by board; SPIDAR motor i uses current channel i and counter channel i;
//   - encoder counts: the 16-bit pos is unwrapped to int32 (count += int16(p - int16(count)));
//   - the reply reader (uart::ReplyReader, spidar_uart_reader.hpp) keeps partial input in a
//     ring buffer; it is driven by ppoll() with a
//     deadline of reply_timeout_us per exchange: a lost or short reply drops that tick's
//     update (counted), never stalls the loop, and never leaves a stale read position: bytes
//     still incomplete at the start of the next tick are discarded (counted as a resync);
//     a late reply that is complete by then is taken (the newest counts win) and makes that
//     tick report true, so a steady ~1 ms USB latency does not freeze the pose;
//   - a reply that would move a string faster than max_count_step counts per tick is taken
//     for a false header (no checksum on this line) and skipped byte by byte;
//   - when the port goes away (unplugged), the loop hands it to the driver's reopener thread,
//     which closes it, tries to reopen it every reconnect_interval_ms and renegotiates the
//     lengths on the new line; exchange() reports false and sends nothing meanwhile (no
//     device: SpidarDevice holds the pose and its output is void until recalibrate()), and
//     takes the port back, ready, at the first tick after the reopener has finished.
// Nothing in exchange() allocates, locks, logs, opens or configures a port: the hand-over is
// one atomic word each way (lost, ready), and a wake-up of the reopener when the port is lost.
// One thread owns a SpidarUart and calls exchange(); the reopener is internal to it.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "haptics/devices/spidar/uart/serial_port.hpp"
#include "haptics/devices/spidar/spidar_io.hpp"
#include "haptics/devices/spidar/uart/spidar_uart_protocol.hpp"
#include "haptics/devices/spidar/uart/spidar_uart_reader.hpp"

namespace oph::haptics {

/// A board that answered the enumeration probe: the fields of its BOARD_INFO reply.
struct SpidarBoardInfo {
    int id = 0;  ///< from the echoed header, checked against the probed id
    int model = 0;
    int n_target = 0, n_motor = 0, n_current = 0, n_force = 0, n_touch = 0;
    /// The host's model entry, or nullptr for a model number it does not know.
    const uart::BoardModel* known = nullptr;
    bool supported() const { return known && known->lengths_known; }
    /// "id 1: B5M (model 7), 8 motors, 8 currents, 4 forces" (host table counts).
    std::string summary() const;
};

/// Probes board ids 0..7 on an open port (spidar-uart.md section 3), waiting up to
/// timeout_us per id for the 7-byte BOARD_INFO reply. A board is accepted when the reply
/// arrived whole, echoes the probed header, has model > 0 and 0 < nMotor+nCurrent+nForce < 100.
std::vector<SpidarBoardInfo> probe_spidar_boards(SerialPort& port, long timeout_us = 50000);

/// The reply to the BOARD_INFO probe of board `id` among the bytes read so far: the first
/// echo of its header that has the six fields after it, or nullptr when none has yet.
const std::uint8_t* find_board_info_reply(std::span<const std::uint8_t> bytes, int id);

/// The fields of a BOARD_INFO reply (header first), or nullopt when the board is not
/// accepted: model 0, or nMotor + nCurrent + nForce not in 1..99.
std::optional<SpidarBoardInfo> decode_board_info(std::span<const std::uint8_t, uart::kBoardInfoReplyLength> reply);

struct SpidarUartOptions {
    std::string port;                ///< e.g. /dev/ttyUSB0, or an emulator's pty or symlink
    /// Longest wait for a tick's replies (us); 0 = auto: 600 us, plus the wire time of each
    /// further board's packets (305 us at 2 Mbit/s). In [0, 100000].
    long reply_timeout_us = 0;
    long write_timeout_us = 100;     ///< longest wait for room in the output buffer, [0, 100000]
    long probe_timeout_us = 50000;   ///< per board id during enumeration (not in the loop); a
                                     ///< board answers at once, so only absent ids cost this
    /// Between reopen attempts while the port is gone (ms), in [0, 3600000]; the first attempt
    /// waits this long after the loss too. 0 retries at once, yet at most once a millisecond.
    int reconnect_interval_ms = 100;
    int max_count_step = 1024;       ///< plausible counts per tick per motor (23 m/s of string),
                                     ///< in [1, 32768]
    /// When set, SET_PARAM writes this encoder mask (bit i: motor i counts a quadrature
    /// encoder) to every board after the negotiation, as PCController does; the firmware's
    /// default is 0 (magnetic mode). Unset (the default), nothing is written, as Springhead.
    std::optional<std::uint32_t> encoder_mask;
};

class SpidarUart final : public SpidarIo {
public:
    /// std::invalid_argument naming the field and value when an option is out of range.
    /// Opens the port, enumerates, negotiates lengths and makes one exchange at zero current
    /// to read the starting counts. std::runtime_error naming the port when it cannot be
    /// opened, no board answers (and what was tried), a board's model is unsupported, or the
    /// first reply does not come.
    explicit SpidarUart(SpidarUartOptions options);
    /// Stops and joins the reopener (within about 10 ms, or one reopen attempt in progress).
    ~SpidarUart() override;
    SpidarUart(const SpidarUart&) = delete;
    SpidarUart& operator=(const SpidarUart&) = delete;

    int motor_count() const override { return motor_count_; }
    bool exchange(std::span<const double> motor_volts, std::span<std::int32_t> counts) override;
    const SpidarIoStats& stats() const override { return stats_; }
    std::string describe() const override { return description_; }

    const std::vector<SpidarBoardInfo>& boards() const { return boards_; }
    /// Whether the port is open now (false between an unplug and a successful reopen).
    bool connected() const { return port_.is_open(); }
    /// errno of the last failed reopen (0 when none failed, or since one succeeded); written by
    /// the reopener thread, readable from any thread.
    int last_reopen_error() const { return last_reopen_error_.load(std::memory_order_relaxed); }
    /// Reopen attempts the reopener has made (any thread).
    std::uint64_t reopen_attempts() const { return reopen_attempts_.load(std::memory_order_relaxed); }

    /// SDEC digits for a motor voltage: trunc(V x 4096/3.3), clamped to +-1024; NaN gives 0.
    static std::int16_t volts_to_digits(double volts);

private:
    struct Board {
        std::uint8_t id = 0;
        int first_current = 0;  ///< global D/A channel of its current[0]
        int currents = 0;
    };
    static constexpr int kMaxChannels = uart::ReplyReader::kMaxChannels;

    /// Who holds `spare_`, and what it holds. The loop owns port_ always, and spare_ in kOpen
    /// and kReady; the reopener owns spare_ in kLost. Each transition publishes (release).
    enum Link : int {
        kOpen = 0,      ///< port_ is the line; spare_ empty; the reopener sleeps
        kLost = 1,      ///< spare_ holds the lost port: the reopener closes it and reopens into it
        kReady = 2,     ///< spare_ is open and negotiated: the loop swaps it in at its next tick
        kStopping = 3,  ///< the destructor: the reopener returns
    };

    void negotiate_lengths(SerialPort& port) const;
    void write_encoder_mask(SerialPort& port) const;
    void build_current_packets(std::span<const double> motor_volts);
    long pump(long timeout_us);  // reads what arrives within timeout_us into the reader: bytes read
    void drain_previous_tick();
    void hand_over_lost_port();
    void take_reopened_port();
    void run_reopener();
    bool reopen_into_spare();
    bool sleep_unless_stopping(std::chrono::milliseconds duration) const;

    SpidarUartOptions options_;
    SerialPort port_;
    SerialPort spare_;  // see Link
    std::atomic<int> link_{kOpen};
    std::atomic<int> last_reopen_error_{0};
    std::atomic<std::uint64_t> reopen_attempts_{0};
    std::atomic<bool> reopener_running_{false};  // the constructor waits for it
    std::vector<SpidarBoardInfo> boards_;
    std::array<Board, uart::kMaxBoards> board_{};
    int board_count_ = 0;
    int motor_count_ = 0;
    uart::ReplyReader reader_;  // the boards' replies: counts per global counter channel
    std::array<std::uint8_t, 1024> tx_{};
    std::size_t tx_len_ = 0;
    SpidarIoStats stats_;
    std::string description_;
    std::thread reopener_;  // last: started when every other member is set
};

}  // namespace oph::haptics
