// The host's side of the boards' shared return line (shared/docs/spidar-uart.md section 5):
// bytes go in as they arrive, in any chunks; complete CI_CURRENT replies of the known boards
// come out as unwrapped 32-bit encoder counts. SpidarUart owns one and feeds it from the
// serial port; the tests and fuzz/fuzz_uart_reply.cpp feed it bytes directly.
//
// What it does with the bytes:
//   - partial input is kept in a ring until the rest comes; a full ring is garbage (no reply
//     is that long) and is dropped;
//   - a byte that is not the header of a CI_CURRENT reply of a known board, or a header
//     whose reply would move a string faster than max_count_step counts per tick since that
//     board's last reply, is skipped (there is no checksum on this line); each run of
//     skipped bytes counts one resync;
//   - the 16-bit pos of a taken reply is unwrapped: count += int16(p - int16(count)), in 32
//     bits, wrapping (not overflowing) past the int32 range.
// room(), received(), feed() and every query neither allocate nor throw.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "haptics/devices/spidar/uart/spidar_uart_protocol.hpp"

namespace oph::haptics::uart {

class ReplyReader {
public:
    static constexpr std::size_t kRingSize = 4096;  ///< bytes kept; a power of two
    static constexpr int kMaxChannels = kMaxBoards * kB5mMotors;
    static constexpr std::size_t kReplyLength = kB5mReplyLength[kCurrent];  ///< 41

    /// max_count_step: the plausible counts per tick per motor, in [1, 32768]
    /// (std::invalid_argument naming the value otherwise).
    explicit ReplyReader(int max_count_step = 1024);

    /// Adds the board that answers with header id `id` (0..7), with `motors` (1..8) encoder
    /// counters, numbered after those of the boards added before it. Returns the board's
    /// index. std::invalid_argument for an id out of range or already added, or a bad count.
    int add_board(int id, int motors);
    int board_count() const { return board_count_; }
    /// Counter channels in all (the sum of the boards' motors).
    int channels() const { return channels_; }

    /// Where the next bytes from the line go: the contiguous free part of the ring (never
    /// empty; a full ring is dropped first and counted as a resync).
    std::span<std::uint8_t> room();
    /// `n` (at most room().size()) bytes were written at room(): takes every complete reply.
    void received(std::size_t n);
    /// room() and received() until all of `bytes` is in.
    void feed(std::span<const std::uint8_t> bytes);

    /// Bytes kept (the start of a reply still incomplete).
    std::size_t buffered() const { return tail_ - head_; }
    /// Drops the kept bytes (not counted).
    void discard();
    /// Drops the kept bytes as broken input (the end of a tick's drain), counted as a resync
    /// unless inside a run already counted.
    void drop_partial();

    /// Whether board `index` has had a reply taken since clear_answered().
    bool answered(int index) const { return board_[static_cast<std::size_t>(index)].answered; }
    bool all_answered() const;
    void clear_answered();
    /// Board `index`'s tick ended without its reply: its next reply may move the strings
    /// one more tick's worth.
    void missed(int index) { ++board_[static_cast<std::size_t>(index)].ticks_since_reply; }
    /// Takes every board's next reply as it is, without the step check (a board that was
    /// power-cycled restarts its counters).
    void rebase_all();

    /// The unwrapped count of counter channel `channel` (0 before any reply).
    std::int32_t count(int channel) const { return count_[static_cast<std::size_t>(channel)]; }
    /// Runs of skipped bytes and dropped input since construction or reset_stats().
    std::uint64_t resyncs() const { return resyncs_; }
    /// Replies taken since construction or reset_stats().
    std::uint64_t replies() const { return replies_; }
    void reset_stats();

    /// Whether `h` is the header of a CI_CURRENT reply of a board added here.
    bool expects(std::uint8_t h) const {
        return header_command(h) == kCurrent && board_of_id_[static_cast<std::size_t>(header_board(h))] >= 0;
    }

private:
    struct Board {
        int first_counter = 0;  ///< counter channel of its pos[0]
        int motors = 0;
        bool answered = false;
        bool rebase = true;  ///< take the next reply without the step check
        std::uint64_t ticks_since_reply = 0;
    };

    void parse();
    bool accept(Board& b, const std::uint8_t* packet);
    std::uint8_t at(std::size_t i) const { return ring_[(head_ + i) & (kRingSize - 1)]; }

    int max_count_step_;
    std::array<Board, kMaxBoards> board_{};
    int board_count_ = 0;
    int channels_ = 0;
    std::array<int, kMaxBoards> board_of_id_{};  // -1: no board with that id
    std::array<std::int32_t, kMaxChannels> count_{};
    std::array<std::uint8_t, kRingSize> ring_{};
    std::size_t head_ = 0, tail_ = 0;  // free-running indices
    bool skipping_ = false;            // inside a run of skipped bytes (one resync per run)
    std::uint64_t resyncs_ = 0;
    std::uint64_t replies_ = 0;
};

}  // namespace oph::haptics::uart
