// What a piece of code does that a real-time loop must not: allocate, take a lock, write to
// a file or stream. Used by tests/test_no_allocation.cpp and tests/test_realtime_calls.cpp;
// the counters live in tests/rt_probe.cpp, which is linked into oph_tests only.
//
// Allocations are counted on every thread (a session's loops run on their own threads):
// every form of operator new (plain, array, nothrow, aligned, aligned nothrow) and malloc,
// calloc, realloc, reallocarray, aligned_alloc, posix_memalign, memalign, valloc, pvalloc.
// In a normal build the test program defines those functions itself, forwarding to glibc's
// allocator (__libc_malloc and its siblings), so every block is freed by the allocator that
// made it. Under AddressSanitizer or ThreadSanitizer the sanitizer owns all of them, so the
// program defines none and counts through __sanitizer_install_malloc_and_free_hooks. ASan
// calls the hooks for every form; TSan (clang 14) not for aligned_alloc, memalign and
// posix_memalign, a blind spot NoAllocation.TheCounterSeesEveryFormOfAllocation names.
//
// Locks and writes are counted on the measuring thread only: the program defines the pthread
// lock functions (mutex lock, trylock, timedlock and clocklock; rwlock read and write,
// plain, try, timed and clock; spin lock and trylock) and the write family (write, writev, pwrite, fwrite, fputs, fputc,
// putc, puts, printf, fprintf, vprintf, vfprintf, dprintf, vdprintf, fflush and the
// _unlocked forms that are real functions), and the calls that open, configure or close a
// file or device (open, open64, openat, openat64, close, tcsetattr, fopen, fopen64, fclose), forwarding each to the next definition
// (dlsym(RTLD_NEXT)). Not seen: a lock made of a bare futex or a spinning atomic, and
// output written by a raw syscall instruction. Under a sanitizer those symbols are the
// sanitizer's interceptors, so nothing is defined and `counts_locks_and_writes()` is false.
#pragma once

#include <functional>

namespace oph::test {

struct RtCounts {
    long allocations = 0;  ///< on every thread
    long locks = 0;        ///< pthread locks taken (or tried) by the measuring thread
    long writes = 0;       ///< calls of the write family made by the measuring thread
    long port_calls = 0;   ///< open, close, tcsetattr and fopen/fclose calls by the measuring thread
};

/// Runs f and counts what it did (see above). Not reentrant: one measurement at a time.
RtCounts measure_rt(const std::function<void()>& f);

/// Runs f and returns the allocations made, on every thread, while it ran.
long count_allocations(const std::function<void()>& f);

/// Whether locks, writes and port calls are counted in this build (false under ASan/TSan/MSan).
bool counts_locks_and_writes();

/// How allocations are seen in this build, for messages: "interposition" or "sanitizer hooks".
const char* allocation_counting_method();

}  // namespace oph::test
