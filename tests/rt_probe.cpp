// The counters behind tests/rt_probe.hpp (read its comment first). Linked into oph_tests
// only, never into oph_test_support: an archive member that defines malloc would be pulled
// into every program that links the archive.
#include "tests/rt_probe.hpp"

#include <atomic>
#include <cstddef>

#include "tests/sanitizers.hpp"

namespace {

std::atomic<bool> g_counting_allocations{false};
std::atomic<long> g_allocations{0};

// Trivially constructed thread-locals of the executable: static TLS, no initialisation
// function, safe to touch from inside a lock or write call on any thread.
thread_local bool t_in_region = false;
thread_local long t_locks = 0;
thread_local long t_writes = 0;
thread_local long t_port_calls = 0;

inline void note_allocation() {
    if (g_counting_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

#if defined(OPH_SANITIZER_OWNS_LIBC)

// ---- under a sanitizer: its allocator calls these for every block it hands out --------
#include <sanitizer/allocator_interface.h>

namespace {

void on_malloc(const volatile void*, std::size_t) { note_allocation(); }
void on_free(const volatile void*) {}

// at most a handful of hook pairs can be installed; 0 means there was no room
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);

}  // namespace

namespace oph::test {
bool counts_locks_and_writes() { return false; }
const char* allocation_counting_method() { return g_hooks_installed != 0 ? "sanitizer hooks" : "none (hooks refused)"; }
}  // namespace oph::test

#else

// ---- a normal build: this program's own allocation, lock and write functions -----------
#include <dlfcn.h>
#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sys/uio.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <new>

// glibc's allocator under its own names (exported, GLIBC_2.2.5): what our malloc and its
// siblings forward to, so a block from any of them may be freed by any of them.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
}

extern "C" {

void* malloc(std::size_t size) noexcept {
    note_allocation();
    return __libc_malloc(size);
}

void free(void* p) noexcept { __libc_free(p); }

void* calloc(std::size_t count, std::size_t size) noexcept {
    note_allocation();
    return __libc_calloc(count, size);
}

// every call counts, also a shrink in place: a real-time loop has no business calling it
void* realloc(void* p, std::size_t size) noexcept {
    note_allocation();
    return __libc_realloc(p, size);
}

void* reallocarray(void* p, std::size_t count, std::size_t size) noexcept {
    note_allocation();
    std::size_t bytes = 0;
    if (__builtin_mul_overflow(count, size, &bytes)) {
        errno = ENOMEM;
        return nullptr;
    }
    return __libc_realloc(p, bytes);
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
    note_allocation();
    return __libc_memalign(alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
    note_allocation();
    return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
    note_allocation();
    // POSIX: a power of two and a multiple of sizeof(void*); *out is untouched on failure
    if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
    void* p = __libc_memalign(alignment, size);
    if (p == nullptr) return ENOMEM;
    *out = p;
    return 0;
}

void* valloc(std::size_t size) noexcept {
    note_allocation();
    return __libc_valloc(size);
}

void* pvalloc(std::size_t size) noexcept {
    note_allocation();
    return __libc_pvalloc(size);
}

}  // extern "C"

// Every operator new goes through malloc or aligned_alloc above (counted there, once), and
// every operator delete through free, so new and delete always meet the same allocator.
namespace {

void* new_block(std::size_t size) {
    if (size == 0) size = 1;
    for (;;) {
        if (void* p = malloc(size)) return p;
        const std::new_handler handler = std::get_new_handler();
        if (handler == nullptr) throw std::bad_alloc();
        handler();
    }
}

void* new_aligned_block(std::size_t size, std::align_val_t align) {
    std::size_t a = static_cast<std::size_t>(align);
    if (a < sizeof(void*)) a = sizeof(void*);
    if (size == 0) size = 1;
    for (;;) {
        if (void* p = aligned_alloc(a, size)) return p;
        const std::new_handler handler = std::get_new_handler();
        if (handler == nullptr) throw std::bad_alloc();
        handler();
    }
}

}  // namespace

void* operator new(std::size_t size) { return new_block(size); }
void* operator new[](std::size_t size) { return new_block(size); }
void* operator new(std::size_t size, std::align_val_t align) { return new_aligned_block(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return new_aligned_block(size, align); }

void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return new_block(size);
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return new_block(size);
    } catch (...) {
        return nullptr;
    }
}
void* operator new(std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
    try {
        return new_aligned_block(size, align);
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
    try {
        return new_aligned_block(size, align);
    } catch (...) {
        return nullptr;
    }
}

void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, std::size_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t) noexcept { free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { free(p); }

// ---- locks and writes: counted on the measuring thread, then passed on ------------------
namespace {

inline void note_lock() {
    if (t_in_region) ++t_locks;
}
inline void note_write() {
    if (t_in_region) ++t_writes;
}
inline void note_port_call() {
    if (t_in_region) ++t_port_calls;
}

// The next definition of a symbol (glibc's), looked up once. Racing first calls look up the
// same address, so a plain atomic store is enough.
template <class Fn>
struct Next {
    const char* name;
    std::atomic<Fn> fn{nullptr};

    Fn get() {
        Fn f = fn.load(std::memory_order_acquire);
        if (f == nullptr) {
            void* sym = dlsym(RTLD_NEXT, name);
            if (sym == nullptr) std::abort();  // no libc definition: nothing sane to forward to
            f = reinterpret_cast<Fn>(sym);
            fn.store(f, std::memory_order_release);
        }
        return f;
    }
};

using MutexFn = int (*)(pthread_mutex_t*);
using MutexTimedFn = int (*)(pthread_mutex_t*, const struct timespec*);
using MutexClockFn = int (*)(pthread_mutex_t*, clockid_t, const struct timespec*);
using RwlockFn = int (*)(pthread_rwlock_t*);
using RwlockTimedFn = int (*)(pthread_rwlock_t*, const struct timespec*);
using RwlockClockFn = int (*)(pthread_rwlock_t*, clockid_t, const struct timespec*);
using SpinFn = int (*)(pthread_spinlock_t*);
using WriteFn = ssize_t (*)(int, const void*, std::size_t);
using WritevFn = ssize_t (*)(int, const struct iovec*, int);
using PwriteFn = ssize_t (*)(int, const void*, std::size_t, off_t);
using Pwrite64Fn = ssize_t (*)(int, const void*, std::size_t, off64_t);
using FwriteFn = std::size_t (*)(const void*, std::size_t, std::size_t, FILE*);
using FputsFn = int (*)(const char*, FILE*);
using FputcFn = int (*)(int, FILE*);
using PutsFn = int (*)(const char*);
using FflushFn = int (*)(FILE*);
using VprintfFn = int (*)(const char*, va_list);
using VfprintfFn = int (*)(FILE*, const char*, va_list);
using VdprintfFn = int (*)(int, const char*, va_list);
using OpenFn = int (*)(const char*, int, ...);
using OpenatFn = int (*)(int, const char*, int, ...);
using CloseFn = int (*)(int);
using TcsetattrFn = int (*)(int, int, const struct termios*);
using FopenFn = FILE* (*)(const char*, const char*);
using FcloseFn = int (*)(FILE*);

constinit Next<MutexFn> next_mutex_lock{"pthread_mutex_lock"};
constinit Next<MutexFn> next_mutex_trylock{"pthread_mutex_trylock"};
constinit Next<MutexTimedFn> next_mutex_timedlock{"pthread_mutex_timedlock"};
constinit Next<MutexClockFn> next_mutex_clocklock{"pthread_mutex_clocklock"};
constinit Next<RwlockTimedFn> next_rwlock_timedrdlock{"pthread_rwlock_timedrdlock"};
constinit Next<RwlockTimedFn> next_rwlock_timedwrlock{"pthread_rwlock_timedwrlock"};
constinit Next<RwlockClockFn> next_rwlock_clockrdlock{"pthread_rwlock_clockrdlock"};
constinit Next<RwlockClockFn> next_rwlock_clockwrlock{"pthread_rwlock_clockwrlock"};
constinit Next<RwlockFn> next_rwlock_rdlock{"pthread_rwlock_rdlock"};
constinit Next<RwlockFn> next_rwlock_tryrdlock{"pthread_rwlock_tryrdlock"};
constinit Next<RwlockFn> next_rwlock_wrlock{"pthread_rwlock_wrlock"};
constinit Next<RwlockFn> next_rwlock_trywrlock{"pthread_rwlock_trywrlock"};
constinit Next<SpinFn> next_spin_lock{"pthread_spin_lock"};
constinit Next<SpinFn> next_spin_trylock{"pthread_spin_trylock"};
constinit Next<WriteFn> next_write{"write"};
constinit Next<WritevFn> next_writev{"writev"};
constinit Next<PwriteFn> next_pwrite{"pwrite"};
constinit Next<Pwrite64Fn> next_pwrite64{"pwrite64"};
constinit Next<FwriteFn> next_fwrite{"fwrite"};
constinit Next<FwriteFn> next_fwrite_unlocked{"fwrite_unlocked"};
constinit Next<FputsFn> next_fputs{"fputs"};
constinit Next<FputsFn> next_fputs_unlocked{"fputs_unlocked"};
constinit Next<FputcFn> next_fputc{"fputc"};
constinit Next<FputcFn> next_putc{"putc"};
constinit Next<PutsFn> next_puts{"puts"};
constinit Next<FflushFn> next_fflush{"fflush"};
constinit Next<VprintfFn> next_vprintf{"vprintf"};
constinit Next<VfprintfFn> next_vfprintf{"vfprintf"};
constinit Next<VdprintfFn> next_vdprintf{"vdprintf"};
constinit Next<OpenFn> next_open{"open"};
constinit Next<OpenFn> next_open64{"open64"};
constinit Next<OpenatFn> next_openat{"openat"};
constinit Next<OpenatFn> next_openat64{"openat64"};
constinit Next<CloseFn> next_close{"close"};
constinit Next<TcsetattrFn> next_tcsetattr{"tcsetattr"};
constinit Next<FopenFn> next_fopen{"fopen"};
constinit Next<FopenFn> next_fopen64{"fopen64"};
constinit Next<FcloseFn> next_fclose{"fclose"};

// open's third argument is there only when the flags create a file
inline bool open_takes_mode(int flags) { return (flags & O_CREAT) != 0 || (flags & O_TMPFILE) == O_TMPFILE; }

// Look every symbol up before main, so that no measured call is the first (dlsym may
// allocate); a call made before this runs looks its own symbol up.
__attribute__((constructor(101))) void look_up_next_symbols() {
    next_mutex_lock.get();
    next_mutex_trylock.get();
    next_mutex_timedlock.get();
    next_mutex_clocklock.get();
    next_rwlock_timedrdlock.get();
    next_rwlock_timedwrlock.get();
    next_rwlock_clockrdlock.get();
    next_rwlock_clockwrlock.get();
    next_rwlock_rdlock.get();
    next_rwlock_tryrdlock.get();
    next_rwlock_wrlock.get();
    next_rwlock_trywrlock.get();
    next_spin_lock.get();
    next_spin_trylock.get();
    next_write.get();
    next_writev.get();
    next_pwrite.get();
    next_pwrite64.get();
    next_fwrite.get();
    next_fwrite_unlocked.get();
    next_fputs.get();
    next_fputs_unlocked.get();
    next_fputc.get();
    next_putc.get();
    next_puts.get();
    next_fflush.get();
    next_vprintf.get();
    next_vfprintf.get();
    next_vdprintf.get();
    next_open.get();
    next_open64.get();
    next_openat.get();
    next_openat64.get();
    next_close.get();
    next_tcsetattr.get();
    next_fopen.get();
    next_fopen64.get();
    next_fclose.get();
}

}  // namespace

extern "C" {

int pthread_mutex_lock(pthread_mutex_t* m) noexcept {
    note_lock();
    return next_mutex_lock.get()(m);
}
int pthread_mutex_trylock(pthread_mutex_t* m) noexcept {
    note_lock();
    return next_mutex_trylock.get()(m);
}
int pthread_mutex_timedlock(pthread_mutex_t* m, const struct timespec* t) noexcept {
    note_lock();
    return next_mutex_timedlock.get()(m, t);
}
int pthread_mutex_clocklock(pthread_mutex_t* m, clockid_t clock, const struct timespec* t) noexcept {
    note_lock();
    return next_mutex_clocklock.get()(m, clock, t);
}
int pthread_rwlock_timedrdlock(pthread_rwlock_t* l, const struct timespec* t) noexcept {
    note_lock();
    return next_rwlock_timedrdlock.get()(l, t);
}
int pthread_rwlock_timedwrlock(pthread_rwlock_t* l, const struct timespec* t) noexcept {
    note_lock();
    return next_rwlock_timedwrlock.get()(l, t);
}
int pthread_rwlock_clockrdlock(pthread_rwlock_t* l, clockid_t clock, const struct timespec* t) noexcept {
    note_lock();
    return next_rwlock_clockrdlock.get()(l, clock, t);
}
int pthread_rwlock_clockwrlock(pthread_rwlock_t* l, clockid_t clock, const struct timespec* t) noexcept {
    note_lock();
    return next_rwlock_clockwrlock.get()(l, clock, t);
}
int pthread_rwlock_rdlock(pthread_rwlock_t* l) noexcept {
    note_lock();
    return next_rwlock_rdlock.get()(l);
}
int pthread_rwlock_tryrdlock(pthread_rwlock_t* l) noexcept {
    note_lock();
    return next_rwlock_tryrdlock.get()(l);
}
int pthread_rwlock_wrlock(pthread_rwlock_t* l) noexcept {
    note_lock();
    return next_rwlock_wrlock.get()(l);
}
int pthread_rwlock_trywrlock(pthread_rwlock_t* l) noexcept {
    note_lock();
    return next_rwlock_trywrlock.get()(l);
}
int pthread_spin_lock(pthread_spinlock_t* l) noexcept {
    note_lock();
    return next_spin_lock.get()(l);
}
int pthread_spin_trylock(pthread_spinlock_t* l) noexcept {
    note_lock();
    return next_spin_trylock.get()(l);
}

ssize_t write(int fd, const void* buf, std::size_t n) {
    note_write();
    return next_write.get()(fd, buf, n);
}
ssize_t writev(int fd, const struct iovec* iov, int count) {
    note_write();
    return next_writev.get()(fd, iov, count);
}
ssize_t pwrite(int fd, const void* buf, std::size_t n, off_t offset) {
    note_write();
    return next_pwrite.get()(fd, buf, n, offset);
}
ssize_t pwrite64(int fd, const void* buf, std::size_t n, off64_t offset) {
    note_write();
    return next_pwrite64.get()(fd, buf, n, offset);
}
std::size_t fwrite(const void* p, std::size_t size, std::size_t n, FILE* f) {
    note_write();
    return next_fwrite.get()(p, size, n, f);
}
std::size_t fwrite_unlocked(const void* p, std::size_t size, std::size_t n, FILE* f) {
    note_write();
    return next_fwrite_unlocked.get()(p, size, n, f);
}
int fputs(const char* s, FILE* f) {
    note_write();
    return next_fputs.get()(s, f);
}
int fputs_unlocked(const char* s, FILE* f) {
    note_write();
    return next_fputs_unlocked.get()(s, f);
}
int fputc(int c, FILE* f) {
    note_write();
    return next_fputc.get()(c, f);
}
int putc(int c, FILE* f) {
    note_write();
    return next_putc.get()(c, f);
}
int puts(const char* s) {
    note_write();
    return next_puts.get()(s);
}
int fflush(FILE* f) {
    note_write();
    return next_fflush.get()(f);
}
int vprintf(const char* format, va_list args) {
    note_write();
    return next_vprintf.get()(format, args);
}
int vfprintf(FILE* f, const char* format, va_list args) {
    note_write();
    return next_vfprintf.get()(f, format, args);
}
int vdprintf(int fd, const char* format, va_list args) {
    note_write();
    return next_vdprintf.get()(fd, format, args);
}
int printf(const char* format, ...) {
    note_write();
    va_list args;
    va_start(args, format);
    const int r = next_vprintf.get()(format, args);
    va_end(args);
    return r;
}
int fprintf(FILE* f, const char* format, ...) {
    note_write();
    va_list args;
    va_start(args, format);
    const int r = next_vfprintf.get()(f, format, args);
    va_end(args);
    return r;
}
int dprintf(int fd, const char* format, ...) {
    note_write();
    va_list args;
    va_start(args, format);
    const int r = next_vdprintf.get()(fd, format, args);
    va_end(args);
    return r;
}

// open's mode argument, read where the flags say there is one
static mode_t mode_of(int flags, va_list args) { return open_takes_mode(flags) ? va_arg(args, mode_t) : 0; }

int open(const char* path, int flags, ...) {
    note_port_call();
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_of(flags, args);
    va_end(args);
    return next_open.get()(path, flags, mode);
}
int open64(const char* path, int flags, ...) {
    note_port_call();
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_of(flags, args);
    va_end(args);
    return next_open64.get()(path, flags, mode);
}
int openat(int dir, const char* path, int flags, ...) {
    note_port_call();
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_of(flags, args);
    va_end(args);
    return next_openat.get()(dir, path, flags, mode);
}
int openat64(int dir, const char* path, int flags, ...) {
    note_port_call();
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_of(flags, args);
    va_end(args);
    return next_openat64.get()(dir, path, flags, mode);
}
int close(int fd) {
    note_port_call();
    return next_close.get()(fd);
}
int tcsetattr(int fd, int when, const struct termios* t) noexcept {
    note_port_call();
    return next_tcsetattr.get()(fd, when, t);
}
FILE* fopen(const char* path, const char* mode) {
    note_port_call();
    return next_fopen.get()(path, mode);
}
FILE* fopen64(const char* path, const char* mode) {
    note_port_call();
    return next_fopen64.get()(path, mode);
}
int fclose(FILE* f) {
    note_port_call();
    return next_fclose.get()(f);
}

}  // extern "C"

namespace oph::test {
bool counts_locks_and_writes() { return true; }
const char* allocation_counting_method() { return "interposition"; }
}  // namespace oph::test

#endif

namespace oph::test {

RtCounts measure_rt(const std::function<void()>& f) {
    struct Region {  // closed also when f throws
        Region() {
            g_allocations.store(0);
            t_locks = 0;
            t_writes = 0;
            t_port_calls = 0;
            t_in_region = true;
            g_counting_allocations.store(true);
        }
        ~Region() {
            g_counting_allocations.store(false);
            t_in_region = false;
        }
    };
    {
        const Region region;
        f();
    }
    RtCounts c;
    c.allocations = g_allocations.load();
    c.locks = t_locks;
    c.writes = t_writes;
    c.port_calls = t_port_calls;
    return c;
}

long count_allocations(const std::function<void()>& f) { return measure_rt(f).allocations; }

}  // namespace oph::test
