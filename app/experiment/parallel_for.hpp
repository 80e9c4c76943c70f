// Runs work(i) for i in [0, n) on `threads` threads (the caller's among them), each index
// once; the first exception any index threw is rethrown after all have finished.
#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace oph::haptics {

template <class Work>
void parallel_for(std::size_t n, int threads, const Work& work) {
    std::vector<std::exception_ptr> errors(n);
    std::atomic<std::size_t> next{0};
    const auto drain = [&] {
        for (std::size_t i; (i = next++) < n;) {
            try {
                work(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    };
    std::vector<std::thread> pool;
    try {
        for (int t = 1; t < threads; ++t) pool.emplace_back(drain);
    } catch (...) {  // no thread to start: the threads running finish, then the error
        next = n;
        for (std::thread& t : pool) t.join();
        throw;
    }
    drain();
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
}

}  // namespace oph::haptics
