// hexgen/core/parallel.hpp
// parallel_for: a deterministic static-partition parallel loop over [0, n) on a given number of threads.
//
// threads <= 0 means std::thread::hardware_concurrency(). Block b of the partition always covers the same
// indices for a given (n, threads), and the body must not depend on which thread runs it, so results are
// the same on any thread count when the body writes only to index-owned slots. Exceptions thrown by the
// body are re-thrown on the calling thread (the first one, by block order).
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

#include "config.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Resolves a requested thread count (<= 0: all hardware threads).
inline int resolve_threads(int threads) {
    if (threads > 0) return threads;
    unsigned h = std::thread::hardware_concurrency();
    return h == 0 ? 1 : static_cast<int>(h);
}

/// Calls body(begin, end, block) for contiguous blocks of [0, n); blocks run in parallel.
template <class Body>
void parallel_blocks(std::size_t n, int threads, Body&& body, std::size_t min_block = 1024) {
    const int t = std::max(1, std::min<int>(resolve_threads(threads), static_cast<int>((n + min_block - 1) / std::max<std::size_t>(min_block, 1))));
    if (t <= 1 || n == 0) {
        if (n) body(std::size_t{0}, n, 0);
        return;
    }
    std::vector<std::exception_ptr> errors(t);
    std::vector<std::thread> pool;
    pool.reserve(t - 1);
    auto run = [&](int b) {
        const std::size_t lo = n * b / t, hi = n * (b + 1) / t;
        try {
            body(lo, hi, b);
        } catch (...) {
            errors[b] = std::current_exception();
        }
    };
    for (int b = 1; b < t; ++b) pool.emplace_back(run, b);
    run(0);
    for (auto& th : pool) th.join();
    for (auto& e : errors)
        if (e) std::rethrow_exception(e);
}

/// Calls body(i) for every i in [0, n), in parallel blocks.
template <class Body>
void parallel_for(std::size_t n, int threads, Body&& body, std::size_t min_block = 1024) {
    parallel_blocks(n, threads, [&](std::size_t lo, std::size_t hi, int) {
        for (std::size_t i = lo; i < hi; ++i) body(i);
    }, min_block);
}

/// Calls body(i) for every i in [0, n) on up to `threads` threads that take chunks of `chunk` indices in turn,
/// for loops whose iterations cost very different amounts (boundary vertices with surface queries next to
/// interior ones). Which thread runs an index varies from run to run, so the body must write only index-owned
/// slots and read nothing another index of the same loop writes; then the result is the same on any thread
/// count. An exception stops the loop and the one of the lowest-numbered thread that threw is re-thrown.
template <class Body>
void parallel_for_dynamic(std::size_t n, int threads, Body&& body, std::size_t chunk = 16) {
    chunk = std::max<std::size_t>(chunk, 1);
    const int t = std::max(1, std::min<int>(resolve_threads(threads), static_cast<int>((n + chunk - 1) / chunk)));
    if (t <= 1 || n == 0) {
        for (std::size_t i = 0; i < n; ++i) body(i);
        return;
    }
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    std::vector<std::exception_ptr> errors(t);
    auto run = [&](int b) {
        try {
            for (;;) {
                if (failed.load(std::memory_order_relaxed)) return;
                const std::size_t lo = next.fetch_add(chunk, std::memory_order_relaxed);
                if (lo >= n) return;
                const std::size_t hi = std::min(n, lo + chunk);
                for (std::size_t i = lo; i < hi; ++i) body(i);
            }
        } catch (...) {
            errors[b] = std::current_exception();
            failed.store(true, std::memory_order_relaxed);
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(t - 1);
    for (int b = 1; b < t; ++b) pool.emplace_back(run, b);
    run(0);
    for (auto& th : pool) th.join();
    for (auto& e : errors)
        if (e) std::rethrow_exception(e);
}

/// A barrier for a team of `n` threads that meet often for short phases (a few microseconds of work each):
/// waiting spins (a waking futex costs tens of microseconds on a virtual machine), then yields the core
/// after a few thousand polls so a loaded machine is not held up. wait() returns once all n have arrived.
class SpinBarrier {
public:
    explicit SpinBarrier(int n) : n_(n), count_(n) {}
    void wait() {
        const unsigned g = generation_.load(std::memory_order_acquire);
        if (count_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
            count_.store(n_, std::memory_order_relaxed);
            generation_.fetch_add(1, std::memory_order_release);
            return;
        }
        for (int i = 0; generation_.load(std::memory_order_acquire) == g; ++i) {
            if (i < 4096) {
#if defined(__x86_64__) || defined(__i386__)
                __builtin_ia32_pause();
#endif
            } else {
                std::this_thread::yield();
            }
        }
    }

private:
    const int n_;
    std::atomic<int> count_;
    std::atomic<unsigned> generation_{0};
};

HEXGEN_NAMESPACE_END
