#include "cotilt/agent/parallel_pair.h"

#include <immintrin.h>

namespace cotilt::agent {

namespace {

// Spin this many rounds before sleeping on the futex: the phases of an update
// are milliseconds apart, and a wake-up from sleep costs tens of microseconds.
constexpr int kSpinRounds = 4000;

template <typename Pred>
void spinThenWait(const std::atomic<std::uint32_t>& a, std::uint32_t old, Pred done) {
    for (int i = 0; i < kSpinRounds; ++i) {
        if (done())
            return;
        _mm_pause();
    }
    while (!done())
        a.wait(old, std::memory_order_acquire);
}

} // namespace

ParallelPair::ParallelPair(bool twoThreads) {
    if (twoThreads)
        m_worker = std::thread([this] { workerLoop(); });
}

ParallelPair::~ParallelPair() {
    if (!m_worker.joinable())
        return;
    m_stop.store(true, std::memory_order_release);
    m_posted.fetch_add(1, std::memory_order_release);
    m_posted.notify_one();
    m_worker.join();
}

void ParallelPair::post(void (*fn)(void*), void* arg) {
    m_fn = fn;
    m_arg = arg;
    m_posted.fetch_add(1, std::memory_order_release);
    m_posted.notify_one();
}

void ParallelPair::waitForWorker() {
    const std::uint32_t target = m_posted.load(std::memory_order_relaxed);
    std::uint32_t seen = m_finished.load(std::memory_order_acquire);
    spinThenWait(m_finished, seen, [&] {
        seen = m_finished.load(std::memory_order_acquire);
        return seen == target;
    });
}

void ParallelPair::workerLoop() {
    std::uint32_t done = 0;
    for (;;) {
        spinThenWait(m_posted, done,
                     [&] { return m_posted.load(std::memory_order_acquire) != done; });
        ++done;
        if (m_stop.load(std::memory_order_acquire))
            return;
        m_fn(m_arg);
        m_finished.store(done, std::memory_order_release);
        m_finished.notify_one();
    }
}

} // namespace cotilt::agent
