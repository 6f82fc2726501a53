// An update allocates no memory (every workspace is sized once, and Eigen's
// product buffers stay on the stack): the learner's speed at the paper size is
// mostly avoiding fixed costs like these, and an offline burst of 20,000
// updates should not churn the allocator. Counted by interposing malloc.

#include "cotilt/agent/sac_agent.h"

#include <QtTest>

#include <atomic>

extern "C" void* __libc_malloc(std::size_t);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_mallocs{0};
} // namespace

extern "C" void* malloc(std::size_t n) {
    if (g_counting.load(std::memory_order_relaxed))
        g_mallocs.fetch_add(1, std::memory_order_relaxed);
    return __libc_malloc(n);
}

using namespace cotilt::agent;

class TestAllocation : public QObject {
    Q_OBJECT

private slots:
    void updateAndActDoNotAllocate_data();
    void updateAndActDoNotAllocate();
};

void TestAllocation::updateAndActDoNotAllocate_data() {
    QTest::addColumn<QString>("preset");
    QTest::addColumn<int>("threads");
    QTest::newRow("paper") << "paper" << 1;
    QTest::newRow("sb3") << "sb3" << 1;
    QTest::newRow("sb3, 2 threads") << "sb3" << 2;
}

void TestAllocation::updateAndActDoNotAllocate() {
    QFETCH(QString, preset);
    QFETCH(int, threads);
    SacConfig c = SacConfig::preset(preset.toStdString());
    c.randomUntilFirstReward = false;
    c.threads = threads;
    SacAgent agent(c);
    Rng rng(1);
    float s[6], a[1], s2[6];
    for (int i = 0; i < 500; ++i) {
        rng.fillNormal(s, 6);
        rng.fillNormal(s2, 6);
        randomAction(rng, a, 1);
        agent.addTransition(s, a, -1.0f, s2, false);
    }
    agent.update(); // first calls may set up thread-local state
    const auto snap = agent.snapshot();
    snap->act(s, a, false, rng);

    g_mallocs = 0;
    g_counting = true;
    for (int i = 0; i < 5; ++i)
        agent.update();
    for (int i = 0; i < 100; ++i) {
        agent.act(s, a, false);
        snap->act(s, a, true, rng);
    }
    g_counting = false;
    QCOMPARE(g_mallocs.load(), 0L);
}

QTEST_APPLESS_MAIN(TestAllocation)
#include "test_allocation.moc"
