#include "tests/support/spidar_board_emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace oph::haptics {
namespace {

std::runtime_error sys_error(const std::string& what) {
    return std::runtime_error("board emulator: " + what + ": " + std::strerror(errno));
}

}  // namespace

SpidarBoardEmulator::SpidarBoardEmulator(Options options) : options_(std::move(options)), rng_(options_.seed) {
    if (options_.boards.empty()) throw std::invalid_argument("board emulator: no boards");
    for (const BoardSpec& spec : options_.boards) {
        if (spec.id < 0 || spec.id >= uart::kMaxBoards)
            throw std::invalid_argument("board emulator: board id " + std::to_string(spec.id) + " is not in 0..7");
        for (const Board& other : boards_)
            if (other.spec.id == spec.id)
                throw std::invalid_argument("board emulator: two boards with id " + std::to_string(spec.id));
        Board b;
        b.spec = spec;
        b.lengths.fill(uart::kB5mCommandLength);  // until negotiation, its own table for every id
        boards_.push_back(b);
    }
    open_pty();
    thread_ = std::thread([this] { run(); });
}

SpidarBoardEmulator::~SpidarBoardEmulator() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
    close_pty();
}

void SpidarBoardEmulator::open_pty() {
    const int m = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (m < 0) throw sys_error("posix_openpt");
    if (::grantpt(m) != 0 || ::unlockpt(m) != 0) {
        ::close(m);
        throw sys_error("grantpt/unlockpt");
    }
    char name[128];
    if (::ptsname_r(m, name, sizeof name) != 0) {
        ::close(m);
        throw sys_error("ptsname_r");
    }
    const int s = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (s < 0) {
        ::close(m);
        throw sys_error(std::string("open ") + name);
    }
    // Raw before the driver opens it: otherwise ECHO, ICRNL and ISIG mangle 0x03, 0x0D, ...
    termios t{};
    ::tcgetattr(s, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(s, TCSANOW, &t);
    slave_path_ = name;
    if (!options_.link_path.empty()) {
        ::unlink(options_.link_path.c_str());
        if (::symlink(name, options_.link_path.c_str()) != 0) {
            ::close(s);
            ::close(m);
            throw sys_error("symlink " + options_.link_path + " -> " + name);
        }
    }
    std::lock_guard lock(mutex_);
    master_ = m;
    slave_ = s;
}

void SpidarBoardEmulator::close_pty() {
    if (!options_.link_path.empty()) ::unlink(options_.link_path.c_str());
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
    master_ = slave_ = -1;
    reply_head_ = reply_tail_ = 0;
    for (Board& b : boards_) b.need = 0;  // a board that loses its line mid-packet starts over
}

std::string SpidarBoardEmulator::port() const {
    std::lock_guard lock(mutex_);
    return options_.link_path.empty() ? slave_path_ : options_.link_path;
}

void SpidarBoardEmulator::unplug() {
    request_ = 1;
    while (request_.load() != 0) std::this_thread::sleep_for(std::chrono::microseconds(100));
}

void SpidarBoardEmulator::replug() {
    {
        std::lock_guard lock(mutex_);
        if (master_ >= 0) return;
    }
    open_pty();
}

SpidarBoardEmulator::Board& SpidarBoardEmulator::board(int board_id) {
    for (Board& b : boards_)
        if (b.spec.id == board_id) return b;
    throw std::invalid_argument("board emulator: no board with id " + std::to_string(board_id));
}
const SpidarBoardEmulator::Board& SpidarBoardEmulator::board(int board_id) const {
    return const_cast<SpidarBoardEmulator*>(this)->board(board_id);
}

void SpidarBoardEmulator::set_positions(int board_id, std::span<const std::int32_t> counts) {
    std::lock_guard lock(mutex_);
    Board& b = board(board_id);
    for (std::size_t i = 0; i < counts.size() && i < b.pos.size(); ++i) b.pos[i] = counts[i];
}

void SpidarBoardEmulator::set_motion(Motion motion) {
    std::lock_guard lock(mutex_);
    motion_ = std::move(motion);
}

std::array<std::int16_t, uart::kB5mMotors> SpidarBoardEmulator::currents(int board_id) const {
    std::lock_guard lock(mutex_);
    return board(board_id).current;
}
std::uint64_t SpidarBoardEmulator::current_commands(int board_id) const {
    std::lock_guard lock(mutex_);
    return board(board_id).current_commands;
}
std::uint64_t SpidarBoardEmulator::headers_seen(int board_id, int command) const {
    std::lock_guard lock(mutex_);
    return board(board_id).headers.at(static_cast<std::size_t>(command));
}
std::optional<uart::LengthTable> SpidarBoardEmulator::negotiated_lengths(int board_id, int target_id) const {
    std::lock_guard lock(mutex_);
    const Board& b = board(board_id);
    const auto t = static_cast<std::size_t>(target_id);
    if (!b.negotiated.at(t)) return std::nullopt;
    return b.lengths[t];
}
std::uint64_t SpidarBoardEmulator::skipped_bytes(int board_id) const {
    std::lock_guard lock(mutex_);
    return board(board_id).skipped;
}

std::uint32_t SpidarBoardEmulator::encoder_mask(int board_id) const {
    std::lock_guard lock(mutex_);
    return board(board_id).encoder_mask;
}

void SpidarBoardEmulator::set_silent(int board_id, bool silent) {
    std::lock_guard lock(mutex_);
    board(board_id).silent = silent;
}
void SpidarBoardEmulator::drop_reply_bytes(int replies, int bytes) {
    std::lock_guard lock(mutex_);
    drop_replies_ = replies;
    drop_bytes_ = bytes;
}
void SpidarBoardEmulator::inject_garbage(int replies, int bytes) {
    std::lock_guard lock(mutex_);
    garbage_replies_ = replies;
    garbage_bytes_ = bytes;
}

// ---- the board's thread -------------------------------------------------------

void SpidarBoardEmulator::feed(Board& b, std::uint8_t byte, Clock::time_point now) {
    if (b.need == 0) {
        if (!uart::may_start_packet(byte)) {
            ++b.skipped;
            return;
        }
        const int target = uart::header_board(byte);
        const int length = b.lengths[static_cast<std::size_t>(target)][static_cast<std::size_t>(uart::header_command(byte))];
        b.packet[0] = byte;
        b.have = 1;
        on_header(b, byte, now);
        if (length <= 1) {
            on_packet(b);
        } else {
            b.need = std::min(length, static_cast<int>(b.packet.size()));
        }
        return;
    }
    b.packet[static_cast<std::size_t>(b.have++)] = byte;
    if (b.have == b.need) {
        b.need = 0;
        on_packet(b);
    }
}

void SpidarBoardEmulator::on_header(Board& b, std::uint8_t header, Clock::time_point now) {
    const int command = uart::header_command(header);
    if (uart::header_board(header) != b.spec.id) return;  // another board's packet: skipped by length
    ++b.headers[static_cast<std::size_t>(command)];
    const int reply_length = uart::kB5mReplyLength[static_cast<std::size_t>(command)];
    if (reply_length == 0 || b.silent) return;  // 0 NONE, 2 SET_CMDLEN, 9 SET_PARAM, 10 RESET_SENSOR
    if (command == uart::kCurrent || command == uart::kSensor || command == uart::kDirect || command == uart::kAll)
        if (motion_) motion_(b.spec.id, b.pos, b.current);
    // The snapshot is taken now, at header time; the command's payload is still arriving.
    if (reply_tail_ - reply_head_ == replies_.size()) ++reply_head_;  // full: the oldest is lost
    Reply& r = replies_[reply_tail_++ % replies_.size()];
    r.due = now + std::chrono::microseconds(options_.reply_delay_us);
    r.length = reply_length;
    r.bytes.fill(0);
    r.bytes[0] = header;  // the echo
    if (command == uart::kBoardInfo) {
        const uart::BoardModel* m = uart::find_model(b.spec.model);
        r.bytes[1] = static_cast<std::uint8_t>(b.spec.model);
        r.bytes[2] = uart::kCommandCount;  // nTarget
        r.bytes[3] = static_cast<std::uint8_t>(m ? m->motors : 4);
        r.bytes[4] = static_cast<std::uint8_t>(m && m->model != uart::kB5mModel ? m->currents : 0);  // B5M: 0
        r.bytes[5] = static_cast<std::uint8_t>(m ? m->forces : 0);
        r.bytes[6] = 0;  // nTouch
    } else if (command == uart::kCurrent || command == uart::kSensor || command == uart::kDirect) {
        for (int i = 0; i < uart::kB5mMotors; ++i) {
            const auto p16 = static_cast<std::uint16_t>(b.pos[static_cast<std::size_t>(i)]);  // low 16 bits
            uart::put_i16(&r.bytes[static_cast<std::size_t>(1 + 2 * i)], static_cast<std::int16_t>(p16));
            if (command != uart::kSensor) {  // vel: the count change since the last reply
                const auto v = static_cast<std::int16_t>(static_cast<std::uint16_t>(p16 - b.last_sent_pos[static_cast<std::size_t>(i)]));
                uart::put_i16(&r.bytes[static_cast<std::size_t>(17 + 2 * i)], v);
            }
            b.last_sent_pos[static_cast<std::size_t>(i)] = p16;
        }
        const int force_at = command == uart::kSensor ? 17 : uart::kCurrentReplyForceOffset;
        if (command != uart::kDirect)
            for (int f = 0; f < uart::kB5mForces; ++f)
                uart::put_i16(&r.bytes[static_cast<std::size_t>(force_at + 2 * f)], b.force[static_cast<std::size_t>(f)]);
    }
}

void SpidarBoardEmulator::on_packet(Board& b) {
    const int target = uart::header_board(b.packet[0]);
    const int command = uart::header_command(b.packet[0]);
    if (command == uart::kSetCmdLen && b.have >= 1 + uart::kCommandCount) {  // every board reads it
        auto& table = b.lengths[static_cast<std::size_t>(target)];
        for (int c = 0; c < uart::kCommandCount; ++c) table[static_cast<std::size_t>(c)] = b.packet[static_cast<std::size_t>(1 + c)];
        b.negotiated[static_cast<std::size_t>(target)] = true;
        return;
    }
    if (target != b.spec.id) return;
    if (command == uart::kCurrent && b.have >= 1 + 2 * uart::kB5mMotors) {  // applied after the last byte
        for (int i = 0; i < uart::kB5mMotors; ++i) b.current[static_cast<std::size_t>(i)] = uart::get_i16(&b.packet[static_cast<std::size_t>(1 + 2 * i)]);
        ++b.current_commands;
    }
    if (command == uart::kSetParam && b.have >= 6 && b.packet[1] == uart::kParamEncoderFlags)
        b.encoder_mask = uart::get_u32(&b.packet[2]);
}

void SpidarBoardEmulator::write_line(const std::uint8_t* data, int n) {
    if (master_ < 0 || n <= 0) return;
    // Non-blocking: with nobody reading, the line just loses the bytes.
    (void)!::write(master_, data, static_cast<std::size_t>(n));
}

void SpidarBoardEmulator::send_due_replies(Clock::time_point now) {
    while (reply_head_ != reply_tail_) {
        Reply& r = replies_[reply_head_ % replies_.size()];
        if (r.due > now) break;
        ++reply_head_;
        if (garbage_replies_ > 0) {
            --garbage_replies_;
            std::array<std::uint8_t, 256> junk{};
            const int n = std::min(garbage_bytes_, static_cast<int>(junk.size()));
            for (int i = 0; i < n; ++i) junk[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(rng_() & 0xFF);
            write_line(junk.data(), n);
        }
        int length = r.length;
        if (drop_replies_ > 0) {
            --drop_replies_;
            const int drop = std::min(drop_bytes_, length - 1);
            // the bytes after the header are lost: a short packet with shifted fields
            std::memmove(&r.bytes[1], &r.bytes[static_cast<std::size_t>(1 + drop)], static_cast<std::size_t>(length - 1 - drop));
            length -= drop;
        }
        write_line(r.bytes.data(), length);
    }
}

void SpidarBoardEmulator::run() {
    std::array<std::uint8_t, 512> in{};
    while (running_) {
        if (request_.load() == 1) {
            std::lock_guard lock(mutex_);
            close_pty();
            request_ = 0;
            continue;
        }
        int fd;
        long wait_us = 200;
        {
            std::lock_guard lock(mutex_);
            fd = master_;
            if (reply_head_ != reply_tail_) {
                const auto left = std::chrono::duration_cast<std::chrono::microseconds>(
                    replies_[reply_head_ % replies_.size()].due - Clock::now()).count();
                wait_us = std::clamp<long>(static_cast<long>(left), 0, wait_us);
            }
        }
        if (fd < 0) {
            std::this_thread::sleep_for(std::chrono::microseconds(200));
            continue;
        }
        pollfd p{fd, POLLIN, 0};
        const timespec ts{0, wait_us * 1000};
        const int ready = ::ppoll(&p, 1, &ts, nullptr);
        const auto now = Clock::now();
        std::lock_guard lock(mutex_);
        if (ready > 0 && (p.revents & POLLIN) && master_ == fd) {
            const ssize_t n = ::read(fd, in.data(), in.size());
            for (ssize_t i = 0; i < n; ++i)
                for (Board& b : boards_) feed(b, in[static_cast<std::size_t>(i)], now);
        }
        send_due_replies(Clock::now());
    }
}

}  // namespace oph::haptics
