// Which sanitizer this translation unit is compiled under, for the tests that must behave
// differently there (the allocation, lock and write counters of tests/rt_probe.cpp).
// Clang says so through __has_feature, GCC through __SANITIZE_ADDRESS__/__SANITIZE_THREAD__.
#pragma once

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OPH_ASAN 1
#endif
#if __has_feature(thread_sanitizer)
#define OPH_TSAN 1
#endif
#if __has_feature(memory_sanitizer)
#define OPH_MSAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) && !defined(OPH_ASAN)
#define OPH_ASAN 1
#endif
#if defined(__SANITIZE_THREAD__) && !defined(OPH_TSAN)
#define OPH_TSAN 1
#endif

// A sanitizer with its own allocator and interceptors: malloc, operator new, the pthread
// locks and the write family are its symbols, so the tests must not define them again.
#if defined(OPH_ASAN) || defined(OPH_TSAN) || defined(OPH_MSAN)
#define OPH_SANITIZER_OWNS_LIBC 1
#endif
