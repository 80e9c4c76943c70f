// The board side of the SPIDAR-G6 UART protocol (shared/docs/spidar-uart.md) on a
// pseudo-terminal, for testing the driver without hardware. One or more emulated boards share
// the line as they share the real open-drain return line. It reproduces the firmware's
// behaviour that a driver must cope with:
//   - between packets, 0x00 and bytes >= 0x60 are skipped; packets for other ids are skipped
//     by length; every board reads every SET_CMDLEN and files the table under the target id;
//   - the header is echoed; commands 0, 2, 9 and 10 get no reply;
//   - the reply is a snapshot taken when the header is parsed and is sent reply_delay_us
//     later; the command (new currents) is applied after its last byte;
//   - positions go on the wire as their low 16 bits (they wrap);
//   - a configurable board id (default 1); a B5M reports nCurrent = 0 in its board info.
// Faults for the tests: dropped bytes inside replies, a board that stops answering, garbage
// on the line, and unplugging / replugging the port.
//
// Its thread is the board. The accessors lock a mutex; the motion callback runs on the
// board's thread with that mutex held and must not call back into the emulator.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "haptics/devices/spidar/uart/spidar_uart_protocol.hpp"

namespace oph::haptics {

class SpidarBoardEmulator {
public:
    struct BoardSpec {
        int id = 1;                  ///< 0..7, the firmware's default is 1
        int model = uart::kB5mModel;  ///< reported in BOARD_INFO; packet lengths are the B5M's
    };
    struct Options {
        std::vector<BoardSpec> boards{BoardSpec{}};
        long reply_delay_us = 50;  ///< header parsed -> reply sent (the firmware's timer)
        /// Optional stable name: a symlink to the pty's slave, re-pointed on replug, removed
        /// on unplug (a USB device's node goes away the same way).
        std::string link_path;
        std::uint32_t seed = 12345;  ///< for the garbage bytes
    };
    /// (board id, positions in counts, the currents applied now in SDEC digits): called when
    /// a CI_CURRENT or SENSOR header for that board is parsed, before the snapshot.
    using Motion = std::function<void(int, std::span<std::int32_t>, std::span<const std::int16_t>)>;

    explicit SpidarBoardEmulator(Options options);
    ~SpidarBoardEmulator();
    SpidarBoardEmulator(const SpidarBoardEmulator&) = delete;
    SpidarBoardEmulator& operator=(const SpidarBoardEmulator&) = delete;

    /// What the driver should open: the link when one was asked for, else the pty's slave.
    std::string port() const;

    // ---- the board's state (thread-safe) ----
    void set_positions(int board_id, std::span<const std::int32_t> counts);
    void set_motion(Motion motion);
    /// The currents (SDEC digits) last applied by a complete CI_CURRENT.
    std::array<std::int16_t, uart::kB5mMotors> currents(int board_id) const;
    std::uint64_t current_commands(int board_id) const;  ///< complete CI_CURRENT packets
    std::uint64_t headers_seen(int board_id, int command) const;
    /// The command-length table a board stored for target_id by SET_CMDLEN, if any.
    std::optional<uart::LengthTable> negotiated_lengths(int board_id, int target_id) const;
    std::uint64_t skipped_bytes(int board_id) const;  ///< 0x00 / >= 0x60 between packets
    /// The encoder mask last set by SET_PARAM (type 7); 0, the firmware default, until then.
    std::uint32_t encoder_mask(int board_id) const;

    // ---- faults ----
    void set_silent(int board_id, bool silent);  ///< parses and applies, never answers
    /// The next `replies` replies each lose `bytes` bytes after their header (short packets).
    void drop_reply_bytes(int replies, int bytes);
    /// `bytes` random bytes go on the line before each of the next `replies` replies.
    void inject_garbage(int replies, int bytes);
    /// Closes the pty (the driver sees a hang-up) and removes the link; returns when done.
    void unplug();
    /// A new pty (a new /dev/pts name) and the link pointed at it; returns when done.
    void replug();

private:
    struct Board {
        BoardSpec spec;
        std::array<uart::LengthTable, uart::kMaxBoards> lengths{};  // [target id][command]
        std::array<bool, uart::kMaxBoards> negotiated{};
        std::array<std::int32_t, uart::kB5mMotors> pos{};
        std::array<std::uint16_t, uart::kB5mMotors> last_sent_pos{};
        std::array<std::int16_t, uart::kB5mMotors> current{};
        std::array<std::int16_t, uart::kB5mForces> force{};
        std::array<std::uint64_t, uart::kCommandCount> headers{};
        std::uint64_t current_commands = 0, skipped = 0;
        std::uint32_t encoder_mask = 0;
        bool silent = false;
        // parser: a packet in progress when need > 0
        std::array<std::uint8_t, 128> packet{};
        int need = 0, have = 0;
    };
    struct Reply {
        std::chrono::steady_clock::time_point due;
        std::array<std::uint8_t, 64> bytes{};
        int length = 0;
    };
    using Clock = std::chrono::steady_clock;

    void run();
    void open_pty();
    void close_pty();
    void feed(Board& b, std::uint8_t byte, Clock::time_point now);
    void on_header(Board& b, std::uint8_t header, Clock::time_point now);
    void on_packet(Board& b);
    void send_due_replies(Clock::time_point now);
    void write_line(const std::uint8_t* data, int n);
    Board& board(int board_id);
    const Board& board(int board_id) const;

    Options options_;
    mutable std::mutex mutex_;
    std::vector<Board> boards_;
    Motion motion_;
    std::array<Reply, 64> replies_{};  // ring of queued replies, in due order
    std::size_t reply_head_ = 0, reply_tail_ = 0;
    int drop_replies_ = 0, drop_bytes_ = 0, garbage_replies_ = 0, garbage_bytes_ = 0;
    std::mt19937 rng_;
    int master_ = -1, slave_ = -1;  // the emulator keeps the slave open too (raw, and no EIO)
    std::string slave_path_;
    std::atomic<int> request_{0};  // 1 unplug, 2 replug: done by the thread, then reset to 0
    std::atomic<bool> running_{true};
    std::thread thread_;
};

}  // namespace oph::haptics
