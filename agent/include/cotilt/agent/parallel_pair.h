#pragma once
// Runs two independent pieces of work, either one after the other on the
// calling thread or side by side on the caller and one persistent worker
// thread. The SAC update hands it work that shares no writable state, so both
// modes give bit-identical results.

#include <atomic>
#include <cstdint>
#include <thread>

namespace cotilt::agent {

class ParallelPair {
public:
    explicit ParallelPair(bool twoThreads);
    ~ParallelPair();
    ParallelPair(const ParallelPair&) = delete;
    ParallelPair& operator=(const ParallelPair&) = delete;

    bool twoThreads() const { return m_worker.joinable(); }

    template <typename A, typename B>
    void run(A&& a, B&& b) {
        if (!twoThreads()) {
            a();
            b();
            return;
        }
        post(&invoke<B>, &b);
        a();
        waitForWorker();
    }

private:
    template <typename F>
    static void invoke(void* f) {
        (*static_cast<std::remove_reference_t<F>*>(f))();
    }
    void post(void (*fn)(void*), void* arg);
    void waitForWorker();
    void workerLoop();

    // m_posted counts jobs handed to the worker, m_finished the ones it ended;
    // m_fn/m_arg are written before m_posted is released and read after it is acquired.
    std::atomic<std::uint32_t> m_posted{0};
    std::atomic<std::uint32_t> m_finished{0};
    std::atomic<bool> m_stop{false};
    void (*m_fn)(void*) = nullptr;
    void* m_arg = nullptr;
    std::thread m_worker;
};

} // namespace cotilt::agent
