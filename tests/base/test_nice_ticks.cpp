// base::niceTicks: round 1-2-2.5-5 steps that cover the range, for the live
// plots' axes and the report's figures.

#include "cotilt/base/nice_ticks.h"

#include <QtTest>

#include <cmath>

using cotilt::base::niceTicks;

namespace {

// True if v is a whole multiple of 1, 2, 2.5 or 5 times a power of ten, as step.
bool roundStep(double step) {
    const double magnitude = std::pow(10.0, std::floor(std::log10(step) + 1e-12));
    const double m = step / magnitude;
    for (double nice : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (std::fabs(m - nice) < 1e-9)
            return true;
    return false;
}

} // namespace

class TestNiceTicks : public QObject {
    Q_OBJECT
private slots:
    void returnsOfAFirstBlock() {
        // A training block's returns: -216 … 18 (the axis read -200, -147, -95, -42, 10).
        const std::vector<double> t = niceTicks(-216, 18);
        const std::vector<double> expected{-250, -200, -150, -100, -50, 0, 50};
        QCOMPARE(t, expected);
    }

    void smallLossesGetDecimals() {
        const std::vector<double> t = niceTicks(-0.148, 6.05);
        QVERIFY(!t.empty());
        QCOMPARE(t.front(), -2.0);
        QCOMPARE(t.back(), 8.0);
        QCOMPARE(t[1] - t[0], 2.0);
    }

    void everyRangeIsCoveredWithRoundSteps_data() {
        QTest::addColumn<double>("low");
        QTest::addColumn<double>("high");
        QTest::newRow("score") << 0.0 << 200.0;
        QTest::newRow("period ms") << 0.0 << 1.37;
        QTest::newRow("loss") << 0.0213 << 0.4871;
        QTest::newRow("updates") << 0.0 << 12345.0;
        QTest::newRow("negative") << -95.5 << -42.25;
        QTest::newRow("reversed") << 18.0 << -216.0;
        QTest::newRow("one value") << 7.0 << 7.0;
        QTest::newRow("zero") << 0.0 << 0.0;
    }
    void everyRangeIsCoveredWithRoundSteps() {
        QFETCH(double, low);
        QFETCH(double, high);
        const std::vector<double> t = niceTicks(low, high);
        QVERIFY(t.size() >= 2 && t.size() <= 8);
        QVERIFY(t.front() <= std::min(low, high));
        QVERIFY(t.back() >= std::max(low, high));
        const double step = t[1] - t[0];
        QVERIFY2(roundStep(step), qPrintable(QString::number(step)));
        for (std::size_t i = 0; i < t.size(); ++i) {
            QVERIFY(std::fabs(t[i] - (t[0] + step * static_cast<double>(i))) < step * 1e-9);
            const double k = t[i] / step; // each tick a whole multiple of the step
            QVERIFY(std::fabs(k - std::round(k)) < 1e-9);
        }
    }

    void nonFiniteGivesNoTicks() {
        QVERIFY(niceTicks(0, INFINITY).empty());
        QVERIFY(niceTicks(NAN, 1).empty());
    }
};

QTEST_GUILESS_MAIN(TestNiceTicks)
#include "test_nice_ticks.moc"
