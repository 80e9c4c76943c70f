#include "haptics/devices/spidar/uart/spidar_uart_reader.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace oph::haptics::uart {

ReplyReader::ReplyReader(int max_count_step) : max_count_step_(max_count_step) {
    if (max_count_step < 1 || max_count_step > 32768)
        throw std::invalid_argument("ReplyReader: max_count_step = " + std::to_string(max_count_step) +
                                    ": expected 1 to 32768");
    board_of_id_.fill(-1);
}

int ReplyReader::add_board(int id, int motors) {
    if (id < 0 || id >= kMaxBoards)
        throw std::invalid_argument("ReplyReader: board id " + std::to_string(id) + ": expected 0 to 7");
    if (board_of_id_[static_cast<std::size_t>(id)] >= 0)
        throw std::invalid_argument("ReplyReader: board id " + std::to_string(id) + " is already added");
    if (motors < 1 || motors > kB5mMotors)
        throw std::invalid_argument("ReplyReader: board id " + std::to_string(id) + " has " + std::to_string(motors) +
                                    " motors: expected 1 to 8");
    Board& b = board_[static_cast<std::size_t>(board_count_)];
    b = Board{};
    b.first_counter = channels_;
    b.motors = motors;
    channels_ += motors;
    board_of_id_[static_cast<std::size_t>(id)] = board_count_;
    return board_count_++;
}

std::span<std::uint8_t> ReplyReader::room() {
    if (buffered() == kRingSize) {  // a full ring is garbage: no reply is that long
        discard();
        ++resyncs_;
    }
    const std::size_t at = tail_ & (kRingSize - 1);
    const std::size_t free = std::min(kRingSize - buffered(), kRingSize - at);
    return std::span(ring_).subspan(at, free);
}

void ReplyReader::received(std::size_t n) {
    const std::size_t at = tail_ & (kRingSize - 1);
    tail_ += std::min(n, std::min(kRingSize - buffered(), kRingSize - at));
    parse();
}

void ReplyReader::feed(std::span<const std::uint8_t> bytes) {
    while (!bytes.empty()) {
        const std::span<std::uint8_t> to = room();
        const std::size_t n = std::min(to.size(), bytes.size());
        std::memcpy(to.data(), bytes.data(), n);
        received(n);
        bytes = bytes.subspan(n);
    }
}

void ReplyReader::discard() {
    head_ = tail_;
    skipping_ = false;
}

void ReplyReader::drop_partial() {
    if (buffered() == 0) return;
    if (!skipping_) ++resyncs_;
    discard();
}

bool ReplyReader::all_answered() const {
    for (int k = 0; k < board_count_; ++k)
        if (!board_[static_cast<std::size_t>(k)].answered) return false;
    return true;
}

void ReplyReader::clear_answered() {
    for (int k = 0; k < board_count_; ++k) board_[static_cast<std::size_t>(k)].answered = false;
}

void ReplyReader::rebase_all() {
    for (int k = 0; k < board_count_; ++k) board_[static_cast<std::size_t>(k)].rebase = true;
}

void ReplyReader::reset_stats() {
    resyncs_ = 0;
    replies_ = 0;
}

void ReplyReader::parse() {
    std::array<std::uint8_t, kReplyLength> packet{};
    while (buffered() > 0) {
        const std::uint8_t h = at(0);
        // A CI_CURRENT reply of a known board. A second one in a tick means the first was the
        // previous tick's, late: the newer one is taken too.
        if (expects(h)) {
            if (buffered() < packet.size()) return;  // keep the partial packet for the next read
            for (std::size_t i = 0; i < packet.size(); ++i) packet[i] = at(i);
            Board& b = board_[static_cast<std::size_t>(board_of_id_[static_cast<std::size_t>(header_board(h))])];
            if (accept(b, packet.data())) {
                head_ += packet.size();
                skipping_ = false;
                continue;
            }
        }
        // Not a reply we wait for (garbage, a false header): drop one byte.
        ++head_;
        if (!skipping_) ++resyncs_;
        skipping_ = true;
    }
}

bool ReplyReader::accept(Board& b, const std::uint8_t* packet) {
    // Largest plausible change of a 16-bit count since the board's last reply.
    const std::uint64_t ticks = b.ticks_since_reply + 1;
    const std::uint64_t limit =
        b.rebase ? 32768u : std::min<std::uint64_t>(32768u, ticks * static_cast<std::uint64_t>(max_count_step_));
    std::array<std::int16_t, kB5mMotors> diff{};
    for (int m = 0; m < b.motors; ++m) {
        const auto p = static_cast<std::uint16_t>(get_i16(packet + kCurrentReplyPosOffset + 2 * m));
        const auto last = static_cast<std::uint16_t>(count_[static_cast<std::size_t>(b.first_counter + m)]);
        diff[static_cast<std::size_t>(m)] = static_cast<std::int16_t>(static_cast<std::uint16_t>(p - last));
        if (static_cast<std::uint64_t>(std::abs(int(diff[static_cast<std::size_t>(m)]))) > limit) return false;
    }
    // Unwrap: count += int16(p - int16(count)), in 32 bits (wrapping, never overflowing).
    for (int m = 0; m < b.motors; ++m) {
        std::int32_t& c = count_[static_cast<std::size_t>(b.first_counter + m)];
        c = static_cast<std::int32_t>(static_cast<std::uint32_t>(c) +
                                      static_cast<std::uint32_t>(std::int32_t{diff[static_cast<std::size_t>(m)]}));
    }
    b.answered = true;
    b.rebase = false;
    b.ticks_since_reply = 0;
    ++replies_;
    return true;
}

}  // namespace oph::haptics::uart
