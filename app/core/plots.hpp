// The app's live plot data: fixed-size rings of (time, value) samples, filled by the UI
// thread from the latest tick and physics step (never by the haptic loop). Each series keeps
// its own times: the force and heights are sampled once a frame, the Fig. 8 breakdown once
// a physics step, the loop's rate four times a second.
#pragma once

#include <algorithm>
#include <vector>

namespace oph::app {

class Series {
public:
    static constexpr int kCapacity = 1200;  ///< samples kept (20 s at 60 frames/s, 12 s of 100 Hz steps)
    Series() : times_s_(kCapacity, 0.0), values_(kCapacity, 0.0f) {}
    /// A sample at simulated time t_s (s). A time before the newest sample's starts the series
    /// again: a new session (a rebuild, a reset) counts its time from 0.
    void push(double t_s, float v) {
        if (count_ > 0 && t_s < time(count_ - 1)) clear();
        times_s_[static_cast<std::size_t>(head_)] = t_s;
        values_[static_cast<std::size_t>(head_)] = v;
        head_ = (head_ + 1) % kCapacity;
        count_ = std::min(count_ + 1, kCapacity);
    }
    void clear() { head_ = count_ = 0; }
    int count() const { return count_; }
    /// The i-th sample from the oldest (0 <= i < count()).
    double time(int i) const { return times_s_[index(i)]; }
    float value(int i) const { return values_[index(i)]; }
    float latest() const { return count_ ? value(count_ - 1) : 0.0f; }
    double latest_time() const { return count_ ? time(count_ - 1) : 0.0; }
    float min() const { return count_ ? *std::min_element(values_.begin(), values_.begin() + count_) : 0.0f; }
    float max() const { return count_ ? *std::max_element(values_.begin(), values_.begin() + count_) : 0.0f; }
    /// The first sample at or after t_s (count() when none): a binary search, O(log n).
    int first_at_or_after(double t_s) const {
        int lo = 0, hi = count_;
        while (lo < hi) {
            const int mid = (lo + hi) / 2;
            if (time(mid) < t_s) lo = mid + 1; else hi = mid;
        }
        return lo;
    }

private:
    std::size_t index(int i) const {
        const int oldest = count_ < kCapacity ? 0 : head_;
        return static_cast<std::size_t>((oldest + i) % kCapacity);
    }
    std::vector<double> times_s_;
    std::vector<float> values_;
    int head_ = 0;
    int count_ = 0;
};

struct Plots {
    Series force_y_N;        ///< rendered force, vertical component (N)
    Series force_N;          ///< |F| (N)
    Series device_y_mm;      ///< the paper's Fig. 7: device, proxy and nearest-particle height
    Series proxy_y_mm;
    Series particle_y_mm;
    Series haptic_us;        ///< the paper's Fig. 8, per physics step: the haptic ticks' compute
    Series deform_us;        ///< the OP step with the coupling
    Series blend_us;         ///< skinning + BVH refit
    Series total_us;
    Series rate_hz;          ///< haptic loop rate, 1 / median period (threaded; 4 samples per second)
    Series p99_jitter_us;    ///< p99 period - nominal period over the same window (µs)
    void clear() {
        for (Series* s : {&force_y_N, &force_N, &device_y_mm, &proxy_y_mm, &particle_y_mm, &haptic_us, &deform_us,
                          &blend_us, &total_us, &rate_hz, &p99_jitter_us})
            s->clear();
    }
};

}  // namespace oph::app
