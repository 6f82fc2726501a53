// One and two Adam steps against values worked out by hand from PyTorch's
// update equations (torch.optim.Adam defaults β = (0.9, 0.999), ε = 1e-8).

#include "cotilt/agent/adam.h"

#include <QtTest>

using namespace cotilt::agent;

class TestAdam : public QObject {
    Q_OBJECT

private slots:
    void firstStepMovesEachParameterByLrTowardsMinusGradientSign();
    void secondStepAppliesBiasCorrection();
    void floatMatchesDouble();
};

// p = (1, −2, 0.5), g = (0.1, −0.2, 0), lr 0.1.
// m = 0.1·g = (0.01, −0.02, 0); v = 0.001·g² = (1e-5, 4e-5, 0);
// bias corrections 1 − 0.9 = 0.1 and 1 − 0.999 = 0.001, so step size lr/0.1 = 1 and
// denominator √v/√0.001 + ε = (0.1, 0.2, 0) + 1e-8:
// p0 = 1 − 0.01/(0.1 + 1e-8) = 0.90000001, p1 = −2 + 0.02/(0.2 + 1e-8) = −1.900000005,
// p2 = 0.5 − 0/(0 + 1e-8) = 0.5.
void TestAdam::firstStepMovesEachParameterByLrTowardsMinusGradientSign() {
    Adam<double> adam(3, AdamSettings{0.1, 0.9, 0.999, 1e-8});
    double p[3] = {1.0, -2.0, 0.5};
    const double g[3] = {0.1, -0.2, 0.0};
    adam.step(p, g);
    QCOMPARE(adam.steps(), std::uint64_t(1));
    QVERIFY(std::abs(p[0] - (1.0 - 0.01 / (0.1 + 1e-8))) < 1e-14);
    QVERIFY(std::abs(p[1] - (-2.0 + 0.02 / (0.2 + 1e-8))) < 1e-14);
    QCOMPARE(p[2], 0.5);
    QVERIFY(std::abs(adam.firstMoment()(1) - (-0.02)) < 1e-15);
    QVERIFY(std::abs(adam.secondMoment()(1) - 4e-5) < 1e-18);
}

// Second gradient (0.3, 0.1, −1). For p2, seen first now: m = 0.9·0 + 0.1·(−1) = −0.1,
// v = 0.001·1 = 0.001, corrections 1 − 0.9² = 0.19 and 1 − 0.999² = 0.001999:
// p2 = 0.5 + (0.1/0.19)·0.1/(√0.001/√0.001999 + 1e-8) = 0.5744136813...
// p0: m = 0.9·0.01 + 0.1·0.3 = 0.039, v = 0.999·1e-5 + 0.001·0.09 = 9.999e-5,
// p0 = 0.90000001 − (0.1/0.19)·0.039/(√9.999e-5/√0.001999 + 1e-8) = 0.8082219022...
void TestAdam::secondStepAppliesBiasCorrection() {
    Adam<double> adam(3, AdamSettings{0.1, 0.9, 0.999, 1e-8});
    double p[3] = {1.0, -2.0, 0.5};
    const double g1[3] = {0.1, -0.2, 0.0}, g2[3] = {0.3, 0.1, -1.0};
    adam.step(p, g1);
    adam.step(p, g2);
    const double p2 = 0.5 + (0.1 / 0.19) * 0.1 / (std::sqrt(0.001) / std::sqrt(0.001999) + 1e-8);
    const double p0 = 0.900000009999999 -
                      (0.1 / 0.19) * 0.039 / (std::sqrt(9.999e-5) / std::sqrt(0.001999) + 1e-8);
    QVERIFY2(std::abs(p[2] - p2) < 1e-12, qPrintable(QString::number(p[2], 'g', 17)));
    QVERIFY2(std::abs(p[0] - p0) < 1e-12, qPrintable(QString::number(p[0], 'g', 17)));
    QVERIFY(std::abs(p[0] - 0.8082219022055899) < 1e-12);
    QVERIFY(std::abs(p[1] - (-1.873366302718676)) < 1e-12);
    QVERIFY(std::abs(p[2] - 0.5744136813045929) < 1e-12);
}

void TestAdam::floatMatchesDouble() {
    Adam<float> adam(3, AdamSettings{0.1, 0.9, 0.999, 1e-8});
    float p[3] = {1.0f, -2.0f, 0.5f};
    const float g1[3] = {0.1f, -0.2f, 0.0f}, g2[3] = {0.3f, 0.1f, -1.0f};
    adam.step(p, g1);
    adam.step(p, g2);
    QVERIFY(std::abs(p[0] - 0.8082219022055899) < 1e-6);
    QVERIFY(std::abs(p[1] - (-1.873366302718676)) < 1e-6);
    QVERIFY(std::abs(p[2] - 0.5744136813045929) < 1e-6);
}

QTEST_APPLESS_MAIN(TestAdam)
#include "test_adam.moc"
