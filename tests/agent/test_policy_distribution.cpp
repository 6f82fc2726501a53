// The tanh-squashed Gaussian: the log-probability the learner uses (the batched
// sampler of the actor step) is a density in action space — it integrates to
// one and its integral up to t matches the Gaussian CDF at atanh(t) — and it
// stays finite where the naive log(1 − tanh² u) would be −∞.

#include "cotilt/agent/tanh_gaussian.h"

#include <QtTest>

using namespace cotilt::agent;
using MatD = Eigen::MatrixXd;

namespace {

// log π(a) at every a of the grid, from the batched sampler given ε = (atanh a − μ)/σ.
Eigen::ArrayXd logDensityOnGrid(double mean, double logStd, const Eigen::ArrayXd& a) {
    const Eigen::Index n = a.size();
    MatD raw(2, n), eps(1, n);
    for (Eigen::Index j = 0; j < n; ++j) {
        raw(0, j) = mean;
        raw(1, j) = logStd;
        eps(0, j) = (std::atanh(a(j)) - mean) / std::exp(logStd);
    }
    TanhGaussianSample<double> s;
    s.resize(1, int(n));
    s.sample(raw, eps, -20.0, 2.0);
    return s.logProb.transpose();
}

// Composite Simpson rule of exp(log π) over [lo, hi] with an even number of intervals.
double integrate(double mean, double logStd, double lo, double hi, int intervals) {
    const double h = (hi - lo) / intervals;
    Eigen::ArrayXd a(intervals + 1);
    for (int i = 0; i <= intervals; ++i)
        a(i) = lo + h * i;
    const Eigen::ArrayXd p = logDensityOnGrid(mean, logStd, a).exp();
    double sum = p(0) + p(intervals);
    for (int i = 1; i < intervals; ++i)
        sum += (i % 2 ? 4 : 2) * p(i);
    return sum * h / 3;
}

double normalCdf(double x) {
    return 0.5 * std::erfc(-x / std::sqrt(2.0));
}

} // namespace

class TestPolicyDistribution : public QObject {
    Q_OBJECT

private slots:
    void densityIntegratesToOneAndMatchesCdf_data();
    void densityIntegratesToOneAndMatchesCdf();
    void logProbStaysFiniteWhenSaturated();
    void clampsLogStd();
    void scalarAndBatchedAgree();
};

void TestPolicyDistribution::densityIntegratesToOneAndMatchesCdf_data() {
    QTest::addColumn<double>("mean");
    QTest::addColumn<double>("logStd");
    QTest::newRow("centred") << 0.0 << 0.0;
    QTest::newRow("narrow, off centre") << 0.5 << -0.7;
    QTest::newRow("negative mean") << -1.0 << -0.2;
    QTest::newRow("near saturation") << 1.5 << -1.0;
}

void TestPolicyDistribution::densityIntegratesToOneAndMatchesCdf() {
    QFETCH(double, mean);
    QFETCH(double, logStd);
    const double edge = 1 - 1e-12;
    const double total = integrate(mean, logStd, -edge, edge, 200000);
    QVERIFY2(std::abs(total - 1) < 1e-4,
             qPrintable(QString("∫π(a)da = %1").arg(total, 0, 'g', 10)));
    for (double t : {-0.5, 0.2, 0.8}) {
        const double mass = integrate(mean, logStd, -edge, t, 200000);
        const double expected = normalCdf((std::atanh(t) - mean) / std::exp(logStd));
        QVERIFY2(std::abs(mass - expected) < 1e-4,
                 qPrintable(QString("P(a ≤ %1) = %2, expected %3").arg(t).arg(mass).arg(expected)));
    }
}

void TestPolicyDistribution::logProbStaysFiniteWhenSaturated() {
    // u = 30: tanh(u) rounds to 1 and log(1 − tanh² u) naively is −∞; the exact
    // value is 2 log 2 − 2u − 2 log1p(e^{−2u}) ≈ 1.386 − 60.
    MatD raw(2, 1), eps(1, 1);
    raw << 29.0, 0.0;
    eps << 1.0;
    TanhGaussianSample<float> s;
    s.resize(1, 1);
    s.sample(raw.cast<float>(), eps.cast<float>(), -20.f, 2.f);
    const double expected = -0.5 - 0.5 * std::log(2 * M_PI) - (2 * M_LN2 - 60.0);
    QVERIFY(std::isfinite(s.logProb(0)));
    QVERIFY2(std::abs(s.logProb(0) - expected) < 1e-4,
             qPrintable(QString("%1 vs %2").arg(s.logProb(0)).arg(expected)));
    QCOMPARE(s.action(0, 0), 1.0f);
}

void TestPolicyDistribution::clampsLogStd() {
    MatD raw(2, 3), eps(1, 3);
    raw << 0.0, 0.0, 0.0, 5.0, -30.0, 1.0;
    eps << 1.0, 1.0, 1.0;
    TanhGaussianSample<double> s;
    s.resize(1, 3);
    s.sample(raw, eps, -20.0, 2.0);
    QCOMPARE(s.stdDev(0, 0), std::exp(2.0));
    QCOMPARE(s.stdDev(0, 1), std::exp(-20.0));
    QCOMPARE(s.stdDev(0, 2), std::exp(1.0));
    // Clamped log σ gets no gradient (as torch.clamp), the unclamped one does.
    MatD g = MatD::Zero(1, 3), dRaw(2, 3);
    s.backward(g, 1.0, eps, dRaw);
    QCOMPARE(dRaw(1, 0), 0.0);
    QCOMPARE(dRaw(1, 1), 0.0);
    QVERIFY(dRaw(1, 2) != 0.0);
}

void TestPolicyDistribution::scalarAndBatchedAgree() {
    MatD raw(2, 1), eps(1, 1);
    raw << 0.3, -0.4;
    eps << -1.2;
    TanhGaussianSample<double> s;
    s.resize(1, 1);
    s.sample(raw, eps, -20.0, 2.0);
    const double u = 0.3 + std::exp(-0.4) * -1.2;
    QVERIFY(std::abs(s.logProb(0) - tanhGaussianLogProb(0.3, -0.4, u)) < 1e-12);
    // And both equal log N(u; μ, σ) − log(1 − tanh² u) computed directly.
    const double direct =
        -0.5 * 1.44 + 0.4 - 0.5 * std::log(2 * M_PI) - std::log(1 - std::tanh(u) * std::tanh(u));
    QVERIFY(std::abs(s.logProb(0) - direct) < 1e-12);
}

QTEST_APPLESS_MAIN(TestPolicyDistribution)
#include "test_policy_distribution.moc"
