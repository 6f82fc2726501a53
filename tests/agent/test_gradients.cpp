// Hand-written backward passes against central finite differences, in double
// precision on the same templated code the learner runs in float: every layer
// of the MLP (tanh and ReLU, with and without layer normalisation and dropout,
// the critics of DroQ), and every loss of the SAC update (critics,
// actor, α, and V for the value-network variant; a REDQ ensemble of 3 and 4
// critics with a subset in the target). Then float against double.

#include "cotilt/agent/sac_core.h"

#include <QtTest>

#include <functional>

using namespace cotilt::agent;
using MatD = Eigen::MatrixXd;

namespace {

// Largest relative error |g − fd| / max(|g|, |fd|, floor) over parameters i.
struct Comparison {
    double maxRel = 0;
    Eigen::Index worst = -1;
    double g = 0, fd = 0;
};

Comparison compareWithFiniteDifferences(Eigen::VectorXd& params, const Eigen::VectorXd& grad,
                                        const std::function<double()>& loss, Eigen::Index begin = 0,
                                        Eigen::Index end = -1) {
    const double h = 1e-6, floor = 1e-7;
    Comparison c;
    if (end < 0)
        end = params.size();
    for (Eigen::Index i = begin; i < end; ++i) {
        const double saved = params(i);
        params(i) = saved + h;
        const double lp = loss();
        params(i) = saved - h;
        const double lm = loss();
        params(i) = saved;
        const double fd = (lp - lm) / (2 * h);
        const double rel =
            std::abs(grad(i) - fd) / std::max({std::abs(grad(i)), std::abs(fd), floor});
        if (rel > c.maxRel) {
            c.maxRel = rel;
            c.worst = i;
            c.g = grad(i);
            c.fd = fd;
        }
    }
    return c;
}

QString describe(const char* what, const Comparison& c) {
    return QString("%1: relative error %2 at parameter %3 (analytic %4, finite difference %5)")
        .arg(what)
        .arg(c.maxRel)
        .arg(c.worst)
        .arg(c.g, 0, 'g', 10)
        .arg(c.fd, 0, 'g', 10);
}

SacConfig smallConfig(Activation act, SacVariant variant) {
    SacConfig c;
    c.obsDim = 3;
    c.actDim = 2;
    c.hidden = {8, 7};
    c.activation = act;
    c.variant = variant;
    c.batchSize = 6;
    c.initialAlpha = 0.3f;
    c.seed = 11;
    return c;
}

template <typename Scalar>
SacBatch<Scalar> randomBatch(const SacConfig& c, std::uint64_t seed) {
    Rng rng(seed);
    SacBatch<double> b;
    b.resize(c.obsDim, c.actDim, c.batchSize);
    auto fill = [&](MatD& m, double lo, double hi) {
        for (Eigen::Index i = 0; i < m.size(); ++i)
            m.data()[i] = lo + (hi - lo) * rng.uniform01();
    };
    fill(b.obs, -1, 1);
    fill(b.nextObs, -1, 1);
    fill(b.action, -0.9, 0.9);
    fill(b.reward, -1, 1);
    for (int j = 0; j < c.batchSize; ++j)
        b.notDone(0, j) = j == 2 ? 0.0 : 1.0;
    rng.fillNormal(b.noise.data(), std::size_t(b.noise.size()));
    rng.fillNormal(b.noiseNext.data(), std::size_t(b.noiseNext.size()));
    SacBatch<Scalar> out;
    out.obs = b.obs.cast<Scalar>();
    out.nextObs = b.nextObs.cast<Scalar>();
    out.action = b.action.cast<Scalar>();
    out.reward = b.reward.cast<Scalar>();
    out.notDone = b.notDone.cast<Scalar>();
    out.noise = b.noise.cast<Scalar>();
    out.noiseNext = b.noiseNext.cast<Scalar>();
    if (c.criticDropout > 0) {
        out.resizeDropout(c.hidden, c.batchSize, c.criticEnsemble);
        for (auto& m : out.dropout)
            for (Eigen::Index i = 0; i < m.size(); ++i)
                m.data()[i] =
                    Scalar(rng.uniform01() < c.criticDropout ? 0.0 : 1.0 / (1.0 - c.criticDropout));
    }
    if (c.targetSubset < c.criticEnsemble) // REDQ: a fixed subset, the last critics
        for (int k = c.criticEnsemble - c.targetSubset; k < c.criticEnsemble; ++k)
            out.targetCritics.push_back(k);
    return out;
}

// Makes the networks less uniform than at initialisation (bigger weights, so
// the tanh layers are not all in their linear range).
void perturb(SacCore<double>& core, std::uint64_t seed) {
    Rng rng(seed);
    auto jitter = [&](Mlp<double>& net) {
        for (Eigen::Index i = 0; i < net.paramCount(); ++i)
            net.params()(i) *= 1.5 + 0.5 * rng.uniform01();
        // Layer normalisation starts at gain 1, bias 0: move both off it.
        if (net.layerNorm())
            for (int k = 0; k + 1 < net.layers(); ++k) {
                for (Eigen::Index i = 0; i < net.gain(net.params().data(), k).size(); ++i) {
                    net.gain(net.params().data(), k)(i) += 0.3 * (rng.uniform01() - 0.5);
                    net.shift(net.params().data(), k)(i) += 0.4 * (rng.uniform01() - 0.5);
                }
            }
    };
    jitter(core.actor());
    for (int k = 0; k < core.critics(); ++k)
        jitter(core.critic(k));
    if (core.hasValueNetwork()) {
        jitter(core.value());
        jitter(core.valueTarget());
    } else {
        for (int k = 0; k < core.critics(); ++k)
            jitter(core.criticTarget(k));
    }
}

} // namespace

class TestGradients : public QObject {
    Q_OBJECT

private slots:
    void mlpLayers_data();
    void mlpLayers();
    void sacLosses_data();
    void sacLosses();
    void floatPathAgreesWithDouble_data();
    void floatPathAgreesWithDouble();
};

void TestGradients::mlpLayers_data() {
    QTest::addColumn<int>("activation");
    QTest::addColumn<bool>("layerNorm");
    QTest::addColumn<bool>("dropout");
    QTest::newRow("tanh") << int(Activation::Tanh) << false << false;
    QTest::newRow("relu") << int(Activation::ReLU) << false << false;
    QTest::newRow("tanh layernorm") << int(Activation::Tanh) << true << false;
    QTest::newRow("relu layernorm") << int(Activation::ReLU) << true << false;
    QTest::newRow("tanh dropout") << int(Activation::Tanh) << false << true;
    QTest::newRow("relu dropout layernorm") << int(Activation::ReLU) << true << true;
    QTest::newRow("tanh dropout layernorm") << int(Activation::Tanh) << true << true;
}

void TestGradients::mlpLayers() {
    QFETCH(int, activation);
    QFETCH(bool, layerNorm);
    QFETCH(bool, dropout);
    Mlp<double> net({5, 9, 7, 3}, Activation(activation), layerNorm, dropout);
    Rng rng(3);
    net.initialize(rng, WeightInit::PyTorchDefault);
    for (Eigen::Index i = 0; i < net.paramCount(); ++i)
        net.params()(i) *= 2.0;
    if (layerNorm)
        for (int k = 0; k + 1 < net.layers(); ++k)
            for (Eigen::Index i = 0; i < net.gain(net.params().data(), k).size(); ++i) {
                net.gain(net.params().data(), k)(i) = 0.5 + rng.uniform01();
                net.shift(net.params().data(), k)(i) = rng.uniform01() - 0.5;
            }
    const int batch = 4;
    MatD x(5, batch), r(3, batch);
    for (Eigen::Index i = 0; i < x.size(); ++i)
        x.data()[i] = 2 * rng.uniform01() - 1;
    for (Eigen::Index i = 0; i < r.size(); ++i)
        r.data()[i] = 2 * rng.uniform01() - 1;

    Mlp<double>::Workspace ws;
    net.resize(ws, batch);
    if (dropout) // a fixed mask, rate 0.3: the loss is a function of the parameters
        for (auto& m : ws.mask)
            for (Eigen::Index i = 0; i < m.size(); ++i)
                m.data()[i] = rng.uniform01() < 0.3 ? 0.0 : 1.0 / 0.7;
    auto loss = [&] {
        net.forward(x, ws);
        return (ws.output().array() * r.array()).sum();
    };
    loss();
    ws.outputGrad() = r;
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(net.paramCount());
    MatD dx(5, batch);
    net.backward(x, ws, grad.data(), &dx);

    // Each layer's weights and bias on their own, so a wrong layer is named.
    for (int k = 0; k < net.layers(); ++k) {
        const Eigen::Index w0 = net.weights(net.params().data(), k).data() - net.params().data();
        const Eigen::Index wn = net.weights(k).size();
        const Eigen::Index b0 = net.bias(net.params().data(), k).data() - net.params().data();
        const Eigen::Index bn = net.bias(k).size();
        const auto cw = compareWithFiniteDifferences(net.params(), grad, loss, w0, w0 + wn);
        const auto cb = compareWithFiniteDifferences(net.params(), grad, loss, b0, b0 + bn);
        QVERIFY2(cw.maxRel < 1e-3,
                 qPrintable(describe("weights of layer", cw) + QString::number(k)));
        QVERIFY2(cb.maxRel < 1e-3, qPrintable(describe("bias of layer", cb) + QString::number(k)));
        QVERIFY(grad.segment(w0, wn).norm() > 1e-3); // a layer that gets no gradient is a bug too
        if (layerNorm && k + 1 < net.layers()) {
            const Eigen::Index g0 = net.gain(net.params().data(), k).data() - net.params().data();
            const Eigen::Index s0 = net.shift(net.params().data(), k).data() - net.params().data();
            const Eigen::Index n = net.gain(net.params().data(), k).size();
            const auto cg = compareWithFiniteDifferences(net.params(), grad, loss, g0, g0 + n);
            const auto cs = compareWithFiniteDifferences(net.params(), grad, loss, s0, s0 + n);
            QVERIFY2(cg.maxRel < 1e-3,
                     qPrintable(describe("layer-norm gain of layer", cg) + QString::number(k)));
            QVERIFY2(cs.maxRel < 1e-3,
                     qPrintable(describe("layer-norm bias of layer", cs) + QString::number(k)));
            QVERIFY(grad.segment(g0, n).norm() > 1e-3);
        }
    }
    if (layerNorm) {
        // forwardSingle (the snapshots' path, no dropout) agrees with the batch
        // forward pass run with a mask of ones.
        Mlp<double>::Workspace ones;
        net.resize(ones, batch);
        net.forward(x, ones);
        std::vector<double> out(3), scratch(2 * std::size_t(net.maxWidth()));
        for (int j = 0; j < batch; ++j) {
            net.forwardSingle(x.col(j).data(), out.data(), scratch.data());
            for (int i = 0; i < 3; ++i)
                QVERIFY(std::abs(out[std::size_t(i)] - ones.output()(i, j)) < 1e-12);
        }
    }
    // And the input gradient.
    Eigen::VectorXd xs = Eigen::Map<Eigen::VectorXd>(x.data(), x.size());
    Eigen::VectorXd dxs = Eigen::Map<Eigen::VectorXd>(dx.data(), dx.size());
    auto lossX = [&] {
        x = Eigen::Map<MatD>(xs.data(), 5, batch);
        return loss();
    };
    const auto cx = compareWithFiniteDifferences(xs, dxs, lossX);
    QVERIFY2(cx.maxRel < 1e-3, qPrintable(describe("input", cx)));
}

void TestGradients::sacLosses_data() {
    QTest::addColumn<int>("activation");
    QTest::addColumn<int>("variant");
    QTest::addColumn<bool>("droq"); // critics with layer normalisation and dropout 0.2
    // REDQ: 0 = the twin critics; N = N critics, the target's min over the last 2.
    QTest::addColumn<int>("ensemble");
    const int tanh = int(Activation::Tanh), relu = int(Activation::ReLU);
    const int twin = int(SacVariant::TwinQ), value = int(SacVariant::ValueNetwork);
    QTest::newRow("twin-q tanh") << tanh << twin << false << 0;
    QTest::newRow("twin-q relu") << relu << twin << false << 0;
    QTest::newRow("value-network tanh") << tanh << value << false << 0;
    QTest::newRow("value-network relu") << relu << value << false << 0;
    QTest::newRow("twin-q tanh droq") << tanh << twin << true << 0;
    QTest::newRow("twin-q relu droq") << relu << twin << true << 0;
    QTest::newRow("value-network tanh droq") << tanh << value << true << 0;
    QTest::newRow("redq 3 tanh") << tanh << twin << false << 3;
    QTest::newRow("redq 4 relu droq") << relu << twin << true << 4;
}

void TestGradients::sacLosses() {
    QFETCH(int, activation);
    QFETCH(int, variant);
    QFETCH(bool, droq);
    QFETCH(int, ensemble);
    SacConfig c = smallConfig(Activation(activation), SacVariant(variant));
    if (droq) {
        c.criticLayerNorm = true;
        c.criticDropout = 0.2f;
    }
    if (ensemble > 0) {
        c.criticEnsemble = ensemble;
        c.targetSubset = 2;
    }
    Rng init(c.seed);
    SacCore<double> core(c, init);
    perturb(core, 5);
    const SacBatch<double> b = randomBatch<double>(c, 17);
    ParallelPair sequential(false);

    const SacLosses<double> at = core.step(b, false, true, sequential);
    QVERIFY(std::isfinite(at.critic) && std::isfinite(at.actor));
    const Eigen::VectorXd gActor = core.actorGrad();
    std::vector<Eigen::VectorXd> gQ;
    for (int k = 0; k < core.critics(); ++k)
        gQ.push_back(core.criticGrad(k));
    const Eigen::VectorXd gV = core.hasValueNetwork() ? core.valueGrad() : Eigen::VectorXd();
    const double gLogAlpha = core.logAlphaGrad();

    auto losses = [&] { return core.step(b, false, true, sequential); };

    const auto ca =
        compareWithFiniteDifferences(core.actor().params(), gActor, [&] { return losses().actor; });
    QVERIFY2(ca.maxRel < 1e-3, qPrintable(describe("actor loss w.r.t. the actor", ca)));
    QVERIFY(gActor.norm() > 1e-4);
    for (int k = 0; k < core.critics(); ++k) {
        const auto cq = compareWithFiniteDifferences(core.critic(k).params(), gQ[std::size_t(k)],
                                                     [&] { return losses().critic; });
        QVERIFY2(cq.maxRel < 1e-3,
                 qPrintable(describe("critic loss w.r.t. critic", cq) + QString::number(k + 1)));
        QVERIFY(gQ[k].norm() > 1e-4);
    }
    if (core.hasValueNetwork()) {
        const auto cv =
            compareWithFiniteDifferences(core.value().params(), gV, [&] { return losses().value; });
        QVERIFY2(cv.maxRel < 1e-3, qPrintable(describe("V loss w.r.t. V", cv)));
        QVERIFY(gV.norm() > 1e-4);
    }
    Eigen::VectorXd logAlpha(1), gA(1);
    logAlpha(0) = core.logAlpha();
    gA(0) = gLogAlpha;
    const auto cal = compareWithFiniteDifferences(logAlpha, gA, [&] {
        core.setLogAlpha(logAlpha(0));
        return losses().alphaLoss;
    });
    core.setLogAlpha(logAlpha(0));
    QVERIFY2(cal.maxRel < 1e-3, qPrintable(describe("α loss w.r.t. log α", cal)));
    QVERIFY(std::abs(gLogAlpha) > 1e-6);
}

void TestGradients::floatPathAgreesWithDouble_data() {
    sacLosses_data();
}

void TestGradients::floatPathAgreesWithDouble() {
    QFETCH(int, activation);
    QFETCH(int, variant);
    QFETCH(bool, droq);
    QFETCH(int, ensemble);
    SacConfig c = smallConfig(Activation(activation), SacVariant(variant));
    if (droq) {
        c.criticLayerNorm = true;
        c.criticDropout = 0.2f;
    }
    if (ensemble > 0) {
        c.criticEnsemble = ensemble;
        c.targetSubset = 2;
    }
    c.batchSize = 32;
    Rng initF(c.seed), initD(c.seed);
    SacCore<float> f(c, initF);
    SacCore<double> d(c, initD);
    // Same parameters exactly: the double core takes the float values.
    auto copy = [](const Mlp<float>& from, Mlp<double>& to) {
        to.params() = from.params().cast<double>();
    };
    copy(f.actor(), d.actor());
    for (int k = 0; k < f.critics(); ++k) {
        copy(f.critic(k), d.critic(k));
        if (!f.hasValueNetwork())
            copy(f.criticTarget(k), d.criticTarget(k));
    }
    if (f.hasValueNetwork()) {
        copy(f.value(), d.value());
        copy(f.valueTarget(), d.valueTarget());
    }
    const auto bf = randomBatch<float>(c, 23);
    const auto bd = randomBatch<double>(c, 23);
    ParallelPair sequential(false);

    auto relDiff = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
        return (a - b).norm() / std::max(1e-12, b.norm());
    };
    // Gradients at the same point, then 20 applied updates.
    for (int step = 0; step <= 20; ++step) {
        const bool apply = step > 0;
        const auto lf = f.step(bf, apply, true, sequential);
        const auto ld = d.step(bd, apply, true, sequential);
        if (step == 0) {
            QVERIFY2(relDiff(f.actorGrad().cast<double>(), d.actorGrad()) < 1e-4,
                     "actor gradient: float differs from double");
            for (int k = 0; k < f.critics(); ++k)
                QVERIFY2(relDiff(f.criticGrad(k).cast<double>(), d.criticGrad(k)) < 1e-4,
                         "critic gradient: float differs from double");
        }
        QVERIFY(std::abs(lf.critic - ld.critic) <= 1e-4 * std::max(1.0, std::abs(ld.critic)));
        QVERIFY(std::abs(lf.actor - ld.actor) <= 1e-4 * std::max(1.0, std::abs(ld.actor)));
        QVERIFY(std::abs(lf.alphaLoss - ld.alphaLoss) <=
                1e-4 * std::max(1.0, std::abs(ld.alphaLoss)));
    }
    QVERIFY(relDiff(f.actor().params().cast<double>(), d.actor().params()) < 1e-4);
    QVERIFY(std::abs(f.logAlpha() - d.logAlpha()) < 1e-5);
    QVERIFY(f.logAlpha() != std::log(c.initialAlpha)); // α did learn
}

QTEST_APPLESS_MAIN(TestGradients)
#include "test_gradients.moc"
