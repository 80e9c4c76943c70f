// A serial port on Linux through termios, for the SPIDAR-G6 motor boards: raw mode,
// 2,000,000 baud, 8N1, no flow control (spidar-uart.md section 1). Every wait is a ppoll()
// with a timeout in microseconds, so a caller inside the 1 kHz loop never blocks longer than
// it asked. read_some/write_all/discard_input neither allocate nor throw. A port found gone
// (hang-up, EIO) is marked lost, not closed: its descriptor is closed by close(), try_open()
// or the destructor, so the thread that owns the port next (SpidarUart's reopener) pays for
// a tty close, which may wait for the driver, instead of the 1 kHz loop.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace oph::haptics {

/// The serial device nodes in `dir` (default /dev): ttyUSB<n>, ttyACM<n>, then ttyS<n>, each
/// group by number. Names that are not a prefix plus digits are left out.
std::vector<std::string> list_serial_ports(const std::string& dir = "/dev");

class SerialPort {
public:
    static constexpr int kBaud = 2000000;

    SerialPort() = default;
    SerialPort(const SerialPort&) = delete;
    SerialPort& operator=(const SerialPort&) = delete;
    SerialPort(SerialPort&& other) noexcept;
    SerialPort& operator=(SerialPort&& other) noexcept;
    ~SerialPort();

    /// Opens and configures `path`; std::runtime_error naming the port, the step that failed
    /// and the errno text (e.g. "cannot open serial port '/dev/ttyUSB0': No such file or
    /// directory").
    static SerialPort open(const std::string& path);

    /// The same without throwing or allocating (the reconnect path inside the loop): returns
    /// 0, or the errno of the step that failed, and leaves the port closed then. A lost
    /// descriptor still held is closed first.
    int try_open(const char* path);

    void close();
    /// Open and not found gone.
    bool is_open() const { return fd_ >= 0 && !lost_; }

    /// Waits up to timeout_us (microseconds) for input, then reads what is there, at most
    /// out.size() bytes. Returns the bytes read (0 on timeout), or -1 when the port is gone
    /// (hang-up, EIO: the device was unplugged); the port is closed then.
    long read_some(std::span<std::uint8_t> out, long timeout_us);

    /// Writes all of `bytes`, waiting at most timeout_us for room in the output buffer.
    /// Returns the bytes written (fewer on timeout), or -1 when the port is gone (lost then).
    long write_all(std::span<const std::uint8_t> bytes, long timeout_us);

    /// Drops input the kernel has received but nobody has read (tcflush TCIFLUSH).
    void discard_input();

private:
    explicit SerialPort(int fd) : fd_(fd) {}
    long lose() {
        lost_ = true;
        return -1;
    }
    int fd_ = -1;
    bool lost_ = false;  ///< found gone; fd_ still held until close()
};

}  // namespace oph::haptics
