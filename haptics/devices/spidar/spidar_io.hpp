// The boundary between the SPIDAR-G6 model (geometry, pose, tensions, safety) and whatever
// turns motor commands into string motion: the simulated hardware (spidar_sim) or the UART
// motor boards (spidar_uart, shared/docs/spidar-uart.md). One exchange per 1 kHz tick.
//
// Units on this boundary are the hardware's, so both sides stay honest:
//   commands: signed motor voltage (V) per motor, already multiplied by the frame's signed
//             volts-per-newton (X5R: + on even motors, - on odd) and clamped by the model;
//   counts:   raw encoder counts per motor, unwrapped to 32 bits by the I/O side, before
//             any calibration offset (the model owns offsets and metres per count).
// Implementations must not allocate, lock or log in exchange(): it runs inside the loop.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace oph::haptics {

/// What an exchange did, counted since open (plain data, for the app and the CLI).
struct SpidarIoStats {
    std::uint64_t exchanges = 0;        ///< ticks attempted
    std::uint64_t dropped_replies = 0;  ///< ticks whose reply was lost or short (counts kept)
    std::uint64_t resyncs = 0;          ///< times the reader skipped bytes to find a header
    std::uint64_t reconnects = 0;       ///< times the port was reopened
    std::uint64_t gaps_skipped = 0;     ///< (simulated hardware) stalls longer than kMaxCatchUpPeriods
                                        ///< periods: only their last periods were integrated
};

class SpidarIo {
public:
    virtual ~SpidarIo() = default;
    /// Motors driven (8 for a SPIDAR-G6).
    virtual int motor_count() const = 0;
    /// Sends one command per motor (V, signed, size motor_count()) and fills `counts`
    /// (size motor_count()) with the latest unwrapped encoder counts. Returns false when this
    /// tick's reply was lost: `counts` then holds the last good values and the miss is
    /// counted in stats(). Never blocks longer than a fraction of a tick.
    virtual bool exchange(std::span<const double> motor_volts, std::span<std::int32_t> counts) = 0;
    virtual const SpidarIoStats& stats() const = 0;
    /// A line for the user: the port or "simulated", the boards found.
    virtual std::string describe() const = 0;
};

}  // namespace oph::haptics
