// The app's live plot data: fixed-size rings of samples, filled by the UI thread from the
// latest tick and physics step (never by the haptic loop).
#pragma once

#include <algorithm>
#include <vector>

namespace oph::app {

class Series {
public:
    static constexpr int kCapacity = 600;  ///< samples kept (10 s at 60 frames/s)
    Series() : values_(kCapacity, 0.0f) {}
    void push(float v) {
        values_[static_cast<std::size_t>(head_)] = v;
        head_ = (head_ + 1) % kCapacity;
        count_ = std::min(count_ + 1, kCapacity);
    }
    void clear() { head_ = count_ = 0; }
    const float* data() const { return values_.data(); }
    int count() const { return count_; }
    /// Index of the oldest sample in data() (ImGui's values_offset).
    int offset() const { return count_ < kCapacity ? 0 : head_; }
    float latest() const { return count_ ? values_[static_cast<std::size_t>((head_ + kCapacity - 1) % kCapacity)] : 0.0f; }
    float min() const { return count_ ? *std::min_element(values_.begin(), values_.begin() + count_) : 0.0f; }
    float max() const { return count_ ? *std::max_element(values_.begin(), values_.begin() + count_) : 0.0f; }

private:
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
