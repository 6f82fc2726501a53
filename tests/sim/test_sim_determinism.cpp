// Issue 2, point 4: the same layout, seed and commands give bit-identical
// runs — across two runs and two worlds alive at once — and the hash notices
// a different seed or a single different command.

#include "cotilt/sim/tray_world.h"
#include "sim_test_support.h"

#include <QtTest>

#include <cstdint>
#include <random>
#include <vector>

using namespace cotilt::sim;
using cotilt::sim::testing::shipped;

namespace {

struct Command {
    double x, y;
};

// 1,000 periods of commands, with some of every kind (random, bang-bang, zero, NaN).
std::vector<Command> commandSequence() {
    std::mt19937_64 gen(99);
    std::vector<Command> out;
    for (int k = 0; k < 1000; ++k) {
        const double u = static_cast<double>(gen() >> 11) * 0x1.0p-53 * 2 - 1;
        const double v = static_cast<double>(gen() >> 11) * 0x1.0p-53 * 2 - 1;
        switch (k % 50) {
        case 7:
            out.push_back({std::nan(""), v});
            break;
        case 13:
            out.push_back({u > 0 ? 1.0 : -1.0, v > 0 ? 1.0 : -1.0});
            break;
        default:
            out.push_back({u, v});
        }
    }
    return out;
}

Layout noisyPaper() {
    Layout l = shipped("paper");
    l.positionNoiseStdM = 0.001; // the sensor's random draws are part of what must repeat
    l.startTiltsRad = {{0.1, 0.0}, {0.0, -0.1}, {0.0, 0.0}};
    return l;
}

// Folds the world's state hash after every period; episodes of 200 periods
// start from seeded random points and cycle the layout's start tilts.
class Run {
public:
    Run(const Layout& layout, std::uint64_t seed)
        : m_world(layout, seed) {}
    void period(int k, const Command& c) {
        if (k % 200 == 0) {
            const Vec2 t = m_world.layout().startTiltsRad[(k / 200) % 3];
            m_world.reset(ResetOptions{t.x, t.y});
        }
        m_world.step(c.x, c.y);
        m_hash = (m_hash ^ m_world.stateHash()) * 1099511628211ull;
    }
    std::uint64_t hash() const { return m_hash; }
    const TrayWorld& world() const { return m_world; }

private:
    TrayWorld m_world;
    std::uint64_t m_hash = 1469598103934665603ull;
};

std::uint64_t runAlone(const Layout& layout, std::uint64_t seed, const std::vector<Command>& cmds) {
    Run run(layout, seed);
    for (int k = 0; k < static_cast<int>(cmds.size()); ++k)
        run.period(k, cmds[k]);
    return run.hash();
}

} // namespace

class TestSimDeterminism : public QObject {
    Q_OBJECT

private slots:
    void sameSeedSameHashAcrossRunsAndWorlds() {
        const Layout layout = noisyPaper();
        const std::vector<Command> cmds = commandSequence();

        const std::uint64_t first = runAlone(layout, 42, cmds);
        const std::uint64_t second = runAlone(layout, 42, cmds);

        // Two worlds alive at once, stepped in turn: no state is shared between them.
        Run a(layout, 42), b(layout, 42);
        for (int k = 0; k < 1000; ++k) {
            a.period(k, cmds[k]);
            b.period(k, cmds[k]);
        }
        qInfo("hash of 1000 periods, seed 42: %016llx", static_cast<unsigned long long>(first));
        QCOMPARE(a.world().periodsStepped(), 1000LL);
        QCOMPARE(second, first);
        QCOMPARE(a.hash(), first);
        QCOMPARE(b.hash(), first);
        QCOMPARE(a.world().ballPosition().x, b.world().ballPosition().x);
        QCOMPARE(a.world().lastObservation().ballVy, b.world().lastObservation().ballVy);
    }

    void hashSeesSeedAndCommandChanges() {
        const Layout layout = noisyPaper();
        std::vector<Command> cmds = commandSequence();
        const std::uint64_t reference = runAlone(layout, 42, cmds);
        QVERIFY(runAlone(layout, 43, cmds) != reference);
        cmds[500].x = std::nextafter(cmds[500].x, 2.0); // one command, one ulp
        QVERIFY(runAlone(layout, 42, cmds) != reference);
    }
};

QTEST_GUILESS_MAIN(TestSimDeterminism)
#include "test_sim_determinism.moc"
