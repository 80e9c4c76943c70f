#include "haptics/devices/spidar/uart/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <utility>

namespace oph::haptics {
namespace {

enum class OpenStep { Open, NotATerminal, Configure, Speed };

struct OpenResult {
    int fd = -1;
    int error = 0;
    OpenStep step = OpenStep::Open;
};

timespec to_timespec(long us) {
    if (us < 0) us = 0;
    timespec ts;
    ts.tv_sec = us / 1000000;
    ts.tv_nsec = (us % 1000000) * 1000;
    return ts;
}

long micros_since(std::chrono::steady_clock::time_point t0) {
    return static_cast<long>(
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
}

OpenResult open_configured(const char* path) {
    OpenResult r;
    // O_NONBLOCK: open does not wait for carrier, and reads and writes never block (ppoll waits).
    const int fd = ::open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        r.error = errno;
        return r;
    }
    auto fail = [&](OpenStep step) {
        r.error = errno;
        r.step = step;
        ::close(fd);
        return r;
    };
    termios t{};
    if (::tcgetattr(fd, &t) != 0) return fail(OpenStep::NotATerminal);
    ::cfmakeraw(&t);  // no echo, no ISIG, no CR/LF translation: 0x03 and 0x0D pass unchanged
    t.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CRTSCTS | CSIZE);
    t.c_cflag |= CS8 | CLOCAL | CREAD;  // 8N1, ignore modem lines
    t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (::cfsetispeed(&t, B2000000) != 0 || ::cfsetospeed(&t, B2000000) != 0) return fail(OpenStep::Speed);
    if (::tcsetattr(fd, TCSANOW, &t) != 0) return fail(OpenStep::Configure);
    termios check{};
    if (::tcgetattr(fd, &check) != 0) return fail(OpenStep::Configure);
    if (::cfgetospeed(&check) != B2000000) {
        errno = EINVAL;
        return fail(OpenStep::Speed);
    }
    // Exclusive use, as the reference opens COM ports; and low-latency mode where the driver
    // has it (USB serial bridges). Neither is essential, so failures are ignored (a pty has no
    // serial_struct).
    (void)::ioctl(fd, TIOCEXCL);
    serial_struct ss{};
    if (::ioctl(fd, TIOCGSERIAL, &ss) == 0) {
        ss.flags |= ASYNC_LOW_LATENCY;
        (void)::ioctl(fd, TIOCSSERIAL, &ss);
    }
    (void)::tcflush(fd, TCIOFLUSH);
    r.fd = fd;
    return r;
}

std::string open_error(const std::string& path, const OpenResult& r) {
    const std::string err = std::strerror(r.error);
    switch (r.step) {
        case OpenStep::Open: return "cannot open serial port '" + path + "': " + err;
        case OpenStep::NotATerminal: return "'" + path + "' is not a serial port (tcgetattr: " + err + ")";
        case OpenStep::Configure: return "cannot configure serial port '" + path + "' (tcsetattr: " + err + ")";
        case OpenStep::Speed: return "serial port '" + path + "' does not accept 2000000 baud: " + err;
    }
    return "serial port '" + path + "': " + err;
}

}  // namespace

std::vector<std::string> list_serial_ports(const std::string& dir) {
    std::vector<std::string> ports;
    for (const std::string prefix : {"ttyUSB", "ttyACM", "ttyS"}) {
        std::vector<std::pair<long, std::string>> found;
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
            const std::string name = e.path().filename().string();
            if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
            const std::string num = name.substr(prefix.size());
            if (num.size() > 9 || !std::all_of(num.begin(), num.end(), [](char c) { return c >= '0' && c <= '9'; }))
                continue;
            found.emplace_back(std::stol(num), e.path().string());
        }
        std::sort(found.begin(), found.end());
        for (auto& f : found) ports.push_back(f.second);
    }
    return ports;
}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), lost_(std::exchange(other.lost_, false)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
    if (this != &other) {
        close();
        fd_ = std::exchange(other.fd_, -1);
        lost_ = std::exchange(other.lost_, false);
    }
    return *this;
}

SerialPort::~SerialPort() { close(); }

SerialPort SerialPort::open(const std::string& path) {
    const OpenResult r = open_configured(path.c_str());
    if (r.fd < 0)
        throw std::runtime_error(open_error(path, r));
    return SerialPort(r.fd);
}

int SerialPort::try_open(const char* path) {
    close();
    const OpenResult r = open_configured(path);
    fd_ = r.fd;
    return r.fd < 0 ? r.error : 0;
}

void SerialPort::close() {
    if (fd_ >= 0) {
        (void)::ioctl(fd_, TIOCNXCL);  // the exclusive flag outlives us while others hold the tty
        ::close(fd_);
    }
    fd_ = -1;
    lost_ = false;
}

long SerialPort::read_some(std::span<std::uint8_t> out, long timeout_us) {
    if (!is_open()) return -1;
    if (out.empty()) return 0;
    pollfd p{fd_, POLLIN, 0};
    const timespec ts = to_timespec(timeout_us);
    const int n = ::ppoll(&p, 1, &ts, nullptr);
    if (n < 0) return errno == EINTR ? 0 : lose();
    if (n == 0) return 0;
    if (p.revents & POLLNVAL) return lose();
    // POLLHUP with data still buffered: read the data first; the next call sees the hang-up.
    const ssize_t got = ::read(fd_, out.data(), out.size());
    if (got > 0) return static_cast<long>(got);
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) return (p.revents & (POLLHUP | POLLERR)) ? lose() : 0;
    return lose();  // 0 (end of file: hang-up) or EIO: the device is gone
}

long SerialPort::write_all(std::span<const std::uint8_t> bytes, long timeout_us) {
    if (!is_open()) return -1;
    const auto t0 = std::chrono::steady_clock::now();
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
        if (n > 0) {
            done += static_cast<std::size_t>(n);
            continue;
        }
        if (n < 0 && errno != EAGAIN && errno != EINTR) return lose();
        const long left = timeout_us - micros_since(t0);
        if (left <= 0) break;
        pollfd p{fd_, POLLOUT, 0};
        const timespec ts = to_timespec(left);
        const int r = ::ppoll(&p, 1, &ts, nullptr);
        if (r > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL))) return lose();
    }
    return static_cast<long>(done);
}

void SerialPort::discard_input() {
    if (is_open()) (void)::tcflush(fd_, TCIFLUSH);
}

}  // namespace oph::haptics
