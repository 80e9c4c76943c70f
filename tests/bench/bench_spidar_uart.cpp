// One SpidarUart::exchange() against the board emulator on a pseudo-terminal: encode the 8
// currents, write 61 bytes, wait for the 41-byte reply, parse and unwrap. With a pty there is
// no wire time (61 + 41 bytes at 2 Mbit/s would be ~0.3 ms overlapped on real hardware), so
// this measures the host side plus the emulator thread's wake-up: the driver's own cost and
// the pty round trip, not a hardware figure. Counters: median and p99 per exchange (us),
// dropped replies at the driver's default 600 us budget.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <vector>

#include "tests/support/spidar_board_emulator.hpp"
#include "haptics/devices/spidar/uart/spidar_uart.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::haptics {
namespace {

void BM_SpidarUartExchangeOnPty(benchmark::State& state) {
    SpidarBoardEmulator emu(SpidarBoardEmulator::Options{});
    SpidarUartOptions o;
    o.port = emu.port();
    o.probe_timeout_us = 60000;
    SpidarUart d(o);
    std::array<double, 8> volts{};
    std::array<std::int32_t, 8> counts{};
    std::vector<double> us;
    us.reserve(1 << 16);
    int k = 0;
    for (auto _ : state) {
        volts[static_cast<std::size_t>(k++ % 8)] = 0.3;
        const auto t0 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(d.exchange(volts, counts));
        us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(us.begin(), us.end());
    if (!us.empty()) {
        state.counters["median_us"] = haptics::percentile_sorted(us, 0.50);
        state.counters["p99_us"] = haptics::percentile_sorted(us, 0.99);
    }
    state.counters["dropped"] = static_cast<double>(d.stats().dropped_replies);
    state.counters["resyncs"] = static_cast<double>(d.stats().resyncs);
}
BENCHMARK(BM_SpidarUartExchangeOnPty)->Iterations(5000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace oph::haptics
