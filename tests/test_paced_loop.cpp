// The paced loop: config validation, the statistics against hand-computed values, and real
// runs whose assertions hold on a loaded 2-core machine (tight timing targets live in
// tests/bench/bench_loop.cpp, not here).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <thread>
#include <vector>

#include "haptics/rt/paced_loop.hpp"
#include "haptics/rt/stats.hpp"

namespace oph::haptics {
namespace {

TEST(PacedLoop, ValidatesConfigWithAClearMessage) {
    PacedLoopConfig c;
    EXPECT_EQ(validate(c), "");
    c.rate_Hz = 4000.0;
    EXPECT_EQ(validate(c), "");  // 4 kHz with the default 200 us margin is fine
    c.rate_Hz = 0.0;
    EXPECT_NE(validate(c).find("rate_Hz = 0"), std::string::npos) << validate(c);
    c.rate_Hz = 20000.0;
    EXPECT_NE(validate(c).find("rate_Hz"), std::string::npos);
    c.rate_Hz = std::nan("");
    EXPECT_NE(validate(c).find("rate_Hz"), std::string::npos);
    c = {};
    c.rate_Hz = 5000.0;  // period 200 us: a 200 us margin is not < period
    EXPECT_NE(validate(c).find("spin_margin_s"), std::string::npos) << validate(c);
    c = {};
    c.overrun_factor = 1.0;
    EXPECT_NE(validate(c).find("overrun_factor"), std::string::npos);
    c = {};
    c.history_ticks = 4;
    EXPECT_NE(validate(c).find("history_ticks"), std::string::npos);
    c.rate_Hz = -3.0;
    try {
        PacedLoop loop(c);
        ADD_FAILURE() << "no throw";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("rate_Hz = -3"), std::string::npos) << e.what();
    }
}

TEST(PacedLoop, PercentilesInterpolateBetweenRanks) {
    const std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 1.0), 10.0);
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 0.5), 5.5);     // position 4.5
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 0.9), 9.1);     // position 8.1
    EXPECT_NEAR(percentile_sorted(v, 0.99), 9.91, 1e-12);  // position 8.91
    EXPECT_DOUBLE_EQ(percentile_sorted(std::vector<double>{4.0}, 0.99), 4.0);
    EXPECT_EQ(percentile_sorted(std::vector<double>{}, 0.5), 0.0);
}

// The one percentile definition (haptics/rt/stats.hpp): linear between the closest ranks at
// position p (n - 1), numpy's default. Hand-computed values.
TEST(Stats, PercentileInterpolatesBetweenClosestRanks) {
    const std::vector<double> v = {1, 2, 3, 4};
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 0.5), 2.5);    // position 1.5
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 1.0), 4.0);
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 0.25), 1.75);  // position 0.75
    EXPECT_NEAR(percentile_sorted(v, 0.99), 3.97, 1e-12);  // position 2.97
    EXPECT_DOUBLE_EQ(percentile_sorted(v, 2.0), 4.0);    // clamped to [0, 1]
    EXPECT_DOUBLE_EQ(percentile_sorted(v, -1.0), 1.0);
    EXPECT_TRUE(std::isnan(percentile_sorted(v, std::nan(""))));
    // one value is every quantile of itself; no values give 0
    for (double p : {0.0, 0.5, 0.99, 1.0}) {
        EXPECT_EQ(percentile_sorted(std::vector<double>{7.0}, p), 7.0);
        EXPECT_EQ(percentile(std::vector<double>{7.0}, p), 7.0);
        EXPECT_EQ(percentile_sorted(std::vector<double>{}, p), 0.0);
        EXPECT_EQ(percentile(std::vector<double>{}, p), 0.0);
    }
    // any order: sorted here; NaN values left out; an infinite extreme stays where it is
    EXPECT_DOUBLE_EQ(percentile(std::vector<double>{4, 1, 3, 2}, 0.5), 2.5);
    EXPECT_DOUBLE_EQ(percentile(std::vector<double>{4, std::nan(""), 1, 3, 2}, 0.5), 2.5);
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_DOUBLE_EQ(percentile(std::vector<double>{inf, 1, 2, 3}, 0.0), 1.0);
    EXPECT_EQ(percentile(std::vector<double>{inf, 1, 2, 3}, 1.0), inf);
    // an even count's median is the mean of the middle two (not the upper or lower one)
    EXPECT_DOUBLE_EQ(percentile(std::vector<double>{10, 20, 30, 40, 50, 60}, 0.5), 35.0);
    // and the paced loop's statistics use it
    const std::vector<double> periods = {0.001, 0.002, 0.003, 0.004};
    const TimingStats s = compute_timing_stats(periods, periods, 0.001);
    EXPECT_DOUBLE_EQ(s.period_p50_s, percentile_sorted(periods, 0.5));
    EXPECT_DOUBLE_EQ(s.period_p99_s, percentile_sorted(periods, 0.99));
    EXPECT_DOUBLE_EQ(s.compute_p99_s, percentile(periods, 0.99));
}

TEST(PacedLoop, StatsOfAHandMadeSetOfPeriods) {
    // periods 1..10 ms, shuffled; compute times 0.1..1.0 ms
    const std::vector<double> periods = {0.007, 0.002, 0.010, 0.001, 0.005, 0.009, 0.003, 0.006, 0.004, 0.008};
    const std::vector<double> compute = {0.0004, 0.0001, 0.0010, 0.0002, 0.0003, 0.0009, 0.0005, 0.0008, 0.0006, 0.0007};
    const TimingStats s = compute_timing_stats(periods, compute, 0.004, 1.5);
    EXPECT_EQ(s.samples, 10u);
    EXPECT_NEAR(s.period_mean_s, 0.0055, 1e-15);
    EXPECT_NEAR(s.period_stddev_s, std::sqrt(8.25) * 1e-3, 1e-15);  // population sigma of 1..10 is sqrt(8.25)
    EXPECT_DOUBLE_EQ(s.period_min_s, 0.001);
    EXPECT_DOUBLE_EQ(s.period_max_s, 0.010);
    EXPECT_NEAR(s.period_p50_s, 0.0055, 1e-15);
    EXPECT_NEAR(s.period_p99_s, 0.00991, 1e-15);
    EXPECT_NEAR(s.period_p999_s, 0.009991, 1e-15);
    EXPECT_EQ(s.overruns, 4u);  // > 1.5 x 4 ms: 7, 8, 9, 10 ms
    EXPECT_NEAR(s.compute_mean_s, 0.00055, 1e-15);
    EXPECT_NEAR(s.compute_p50_s, 0.00055, 1e-15);
    EXPECT_NEAR(s.compute_p99_s, 0.000991, 1e-15);
    EXPECT_DOUBLE_EQ(s.compute_max_s, 0.0010);
}

TEST(PacedLoop, OneKilohertzForAThirdOfASecond) {
    PacedLoop loop;  // 1 kHz
    std::atomic<bool> stop{false};
    double first_t = -1.0, last_t = 0.0, prev_t = -1.0;
    int non_increasing = 0;
    loop.run(
        [&](double t) {
            if (first_t < 0.0) first_t = t;
            if (t <= prev_t) ++non_increasing;
            prev_t = last_t = t;
            if (t >= 0.3) stop.store(true, std::memory_order_release);
        },
        stop);
    const TimingStats s = loop.stats();
    // Deadlines are 1 ms apart and never earlier than scheduled, so at most 301 ticks start
    // in [0, 0.3) plus the one that stops; stalls on a busy machine only remove ticks.
    EXPECT_LE(s.ticks, 302u);
    EXPECT_GE(s.ticks, 150u);
    EXPECT_EQ(non_increasing, 0);
    EXPECT_LT(first_t, 0.01);
    EXPECT_GE(last_t, 0.3);
    EXPECT_EQ(s.samples, s.ticks - 1);  // the first tick has no period
    // internally consistent
    EXPECT_LE(s.period_min_s, s.period_p50_s);
    EXPECT_LE(s.period_p50_s, s.period_p99_s);
    EXPECT_LE(s.period_p99_s, s.period_p999_s);
    EXPECT_LE(s.period_p999_s, s.period_max_s);
    EXPECT_NEAR(s.period_mean_s * static_cast<double>(s.samples), last_t - first_t, 1e-9);
    EXPECT_LE(s.compute_p50_s, s.compute_p99_s);
    EXPECT_LE(s.compute_p99_s, s.compute_max_s);
    EXPECT_GE(s.period_min_s, 0.45e-3);  // never a burst: at least half a period apart
    EXPECT_NEAR(s.period_p50_s, 1e-3, 0.25e-3);  // the median tick is on time, even here
    EXPECT_EQ(s.nominal_period_s, 1e-3);
}

TEST(PacedLoop, NeverRunsAheadOfSchedule) {
    PacedLoopConfig c;
    c.rate_Hz = 4000.0;
    PacedLoop loop(c);
    loop.run_ticks([](double) {}, 200);
    const TimingStats s = loop.stats();
    EXPECT_EQ(s.ticks, 200u);
    EXPECT_EQ(s.samples, 199u);
    // tick k starts no earlier than k periods after tick 0 (to the first tick's tiny delay)
    EXPECT_GE(s.period_mean_s, 0.99 * 0.25e-3);
    EXPECT_GE(s.period_min_s, 0.45 * 0.25e-3);
}

TEST(PacedLoop, AStallIsAnOverrunAndReanchorsWithoutABurst) {
    PacedLoop loop;  // 1 kHz
    int k = 0;
    std::vector<double> starts;
    starts.reserve(100);
    loop.run_ticks(
        [&](double t) {
            starts.push_back(t);
            if (k++ == 10) std::this_thread::sleep_for(std::chrono::milliseconds(20));
        },
        60);
    const TimingStats s = loop.stats();
    EXPECT_GE(s.overruns, 1u);
    EXPECT_GE(s.reanchors, 1u);
    EXPECT_GE(s.period_max_s, 0.020);
    // A schedule that tried to catch up would run ~19 ticks back to back after the stall.
    EXPECT_GE(s.period_min_s, 0.45e-3);
    ASSERT_EQ(starts.size(), 60u);
    EXPECT_GE(starts[11] - starts[10], 0.020);
    EXPECT_GE(starts.back() - starts.front(), 0.020 + 48 * 1e-3 * 0.99);  // the stall + 48 periods after it
}

TEST(PacedLoop, StopFromAnotherThreadAndStatsWhileRunning) {
    PacedLoop loop;
    std::atomic<bool> stop{false};
    std::thread th([&] { loop.run([](double) {}, stop); });
    std::uint64_t max_samples_seen = 0;
    for (int i = 0; i < 20; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        const TimingStats s = loop.stats();  // concurrent with the writer: consistent copy
        EXPECT_LE(s.samples, s.ticks);
        EXPECT_LE(s.period_p50_s, s.period_max_s);
        max_samples_seen = std::max(max_samples_seen, s.samples);
    }
    stop.store(true, std::memory_order_release);
    th.join();
    EXPECT_FALSE(loop.running());
    EXPECT_GT(loop.ticks(), 10u);
    EXPECT_GT(max_samples_seen, 0u);
}

TEST(PacedLoop, HistoryRingKeepsTheLastTicks) {
    PacedLoopConfig c;
    c.rate_Hz = 4000.0;
    c.history_ticks = 16;
    PacedLoop loop(c);
    int n = 0;
    loop.run_ticks([&](double) { ++n; }, 100);
    EXPECT_EQ(n, 100);
    const TimingStats s = loop.stats();
    EXPECT_EQ(s.ticks, 100u);
    EXPECT_EQ(s.samples, 16u);
    loop.reset_stats();
    EXPECT_EQ(loop.stats().ticks, 0u);
    EXPECT_EQ(loop.stats().samples, 0u);
}

TEST(PacedLoop, OneRunAtATime) {
    PacedLoop loop;
    bool threw = false;
    loop.run_ticks(
        [&](double) {
            try {
                loop.run_ticks([](double) {}, 1);
            } catch (const std::logic_error&) {
                threw = true;
            }
        },
        1);
    EXPECT_TRUE(threw);
    EXPECT_FALSE(loop.running());
}

TEST(PacedLoop, RealtimeRequestAlwaysSaysWhy) {
    RealtimeResult r;
    // on a thread of its own, so a grant does not change the test runner's scheduling
    std::thread([&] { r = request_realtime_scheduling(10); }).join();
    EXPECT_EQ(r.priority, 10);
    EXPECT_FALSE(r.message.empty());
    if (r.granted)
        EXPECT_NE(r.message.find("granted"), std::string::npos) << r.message;
    else
        EXPECT_NE(r.message.find("refused"), std::string::npos) << r.message;
    std::cout << "[ realtime ] " << r.message << "\n";

    RealtimeResult bad;
    std::thread([&] { bad = request_realtime_scheduling(1000); }).join();
    EXPECT_FALSE(bad.granted);
    EXPECT_NE(bad.message.find("outside"), std::string::npos) << bad.message;
}

}  // namespace
}  // namespace oph::haptics
