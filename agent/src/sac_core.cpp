#include "cotilt/agent/sac_core.h"

#include <algorithm>

namespace cotilt::agent {

namespace {

// Below this width, handing a layer's two backward products to two threads
// costs more in hand-over than it saves.
constexpr int kPairedBackwardWidth = 128;

std::vector<int> netSizes(int in, const std::vector<int>& hidden, int out) {
    std::vector<int> s{in};
    s.insert(s.end(), hidden.begin(), hidden.end());
    s.push_back(out);
    return s;
}

} // namespace

template <typename Scalar>
SacCore<Scalar>::SacCore(const SacConfig& config, Rng& rng)
    : m_config(config)
    , m_obsDim(config.obsDim)
    , m_actDim(config.actDim)
    , m_batch(config.batchSize)
    , m_logStdMin(Scalar(config.logStdMin))
    , m_logStdMax(Scalar(config.logStdMax)) {
    config.validate();
    const int in = m_obsDim, inQ = m_obsDim + m_actDim, b = m_batch;
    const AdamSettings adam{config.lr, config.adamBeta1, config.adamBeta2, config.adamEps};

    m_actor = Net(netSizes(in, config.hidden, 2 * m_actDim), config.activation);
    m_actor.initialize(rng, config.init);
    m_gActor = Vec::Zero(m_actor.paramCount());
    m_optActor = Adam<Scalar>(m_actor.paramCount(), adam);
    m_actor.resize(m_wsPi, b);
    m_samplePi.resize(m_actDim, b);

    const auto n = static_cast<std::size_t>(config.criticEnsemble);
    m_q.resize(n);
    m_gQ.resize(n);
    m_optQ.resize(n);
    m_wsQ.resize(n);
    m_wsQPi.resize(n);
    m_dInput.resize(n);
    for (int k = 0; k < critics(); ++k) {
        m_q[k] = Net(netSizes(inQ, config.hidden, 1), config.activation, config.criticLayerNorm,
                     config.criticDropout > 0.0f);
        m_q[k].initialize(rng, config.init);
        m_gQ[k] = Vec::Zero(m_q[k].paramCount());
        m_optQ[k] = Adam<Scalar>(m_q[k].paramCount(), adam);
        m_q[k].resize(m_wsQ[k], b);
        m_q[k].resize(m_wsQPi[k], b);
        m_dInput[k].resize(inQ, b);
    }
    if (hasValueNetwork()) {
        m_v = Net(netSizes(in, config.hidden, 1), config.activation);
        m_v.initialize(rng, config.init);
        m_vTarget = m_v;
        m_gV = Vec::Zero(m_v.paramCount());
        m_optV = Adam<Scalar>(m_v.paramCount(), adam);
        m_v.resize(m_wsV, b);
        m_v.resize(m_wsVT, b);
    } else {
        m_actor.resize(m_wsPiNext, b);
        m_sampleNext.resize(m_actDim, b);
        m_qTarget.resize(n);
        m_wsQT.resize(n);
        for (int k = 0; k < critics(); ++k) {
            m_qTarget[k] = m_q[k];
            m_q[k].resize(m_wsQT[k], b);
        }
        m_saNext.resize(inQ, b);
    }
    m_logAlpha = Scalar(std::log(config.initialAlpha));
    m_optAlpha = Adam<Scalar>(
        1, AdamSettings{config.alphaLr, config.adamBeta1, config.adamBeta2, config.adamEps});
    m_sa.resize(inQ, b);
    m_sPi.resize(inQ, b);
    m_target.resize(1, b);
    m_dLossDa.resize(m_actDim, b);
}

template <typename Scalar>
void SacCore<Scalar>::polyak(Net& target, const Net& source) const {
    const Scalar tau = Scalar(m_config.tau);
    target.params().array() =
        target.params().array() * (Scalar(1) - tau) + source.params().array() * tau;
}

template <typename Scalar>
void SacCore<Scalar>::setMasks(const SacBatch<Scalar>& b, int k, int pass,
                               typename Net::Workspace& ws) const {
    if (!(m_config.criticDropout > 0.0f))
        return;
    const int h = static_cast<int>(m_config.hidden.size());
    for (int l = 0; l < h; ++l)
        ws.mask[static_cast<std::size_t>(l)] =
            b.dropout[static_cast<std::size_t>(SacBatch<Scalar>::dropoutIndex(k, pass, l, h))];
}

template <typename Scalar>
void SacCore<Scalar>::buildInputs(const SacBatch<Scalar>& b) {
    m_sa.topRows(m_obsDim) = b.obs;
    m_sa.bottomRows(m_actDim) = b.action;
    m_sPi.topRows(m_obsDim) = b.obs;
    m_sPi.bottomRows(m_actDim) = m_samplePi.action;
    if (!hasValueNetwork()) {
        m_saNext.topRows(m_obsDim) = b.nextObs;
        m_saNext.bottomRows(m_actDim) = m_sampleNext.action;
    }
}

template <typename Scalar>
SacLosses<Scalar> SacCore<Scalar>::step(const SacBatch<Scalar>& batch, bool applySteps,
                                        bool learnAlpha, ParallelPair& pair, bool learnActor) {
    m_learnActor = learnActor;
    SacLosses<Scalar> losses =
        hasValueNetwork() ? stepValue(batch, applySteps, pair) : stepTwinQ(batch, applySteps, pair);
    alphaStep(losses, applySteps && learnAlpha && m_config.learnAlpha);
    return losses;
}

template <typename Scalar>
SacLosses<Scalar> SacCore<Scalar>::stepTwinQ(const SacBatch<Scalar>& b, bool apply,
                                             ParallelPair& pair) {
    SacLosses<Scalar> out;
    const Scalar alpha = std::exp(m_logAlpha);
    const Scalar invB = Scalar(1) / Scalar(m_batch);
    out.alpha = alpha;

    // The policy at s' (for the critics' target) and at s (for the actor step):
    // both use the actor as it is before this update.
    pair.run(
        [&] {
            m_actor.forward(b.nextObs, m_wsPiNext);
            m_sampleNext.sample(m_wsPiNext.output(), b.noiseNext, m_logStdMin, m_logStdMax);
        },
        [&] {
            m_actor.forward(b.obs, m_wsPi);
            m_samplePi.sample(m_wsPi.output(), b.noise, m_logStdMin, m_logStdMax);
        });
    buildInputs(b);

    auto criticForward = [&](int k) {
        setMasks(b, k, 0, m_wsQT[k]);
        m_qTarget[k].forward(m_saNext, m_wsQT[k]);
        setMasks(b, k, 1, m_wsQ[k]);
        m_q[k].forward(m_sa, m_wsQ[k]);
    };
    forCritics(pair, criticForward);

    // y = r + γ (1 − d) (min_k Q̄_k(s', a') − α log π(a'|s')), k over the batch's
    // subset of the target critics (REDQ) or all of them.
    if (b.targetCritics.empty()) {
        m_target = m_wsQT[0].output();
        for (int k = 1; k < critics(); ++k)
            m_target.array() = m_target.array().min(m_wsQT[k].output().array());
    } else {
        m_target = m_wsQT[std::size_t(b.targetCritics[0])].output();
        for (std::size_t i = 1; i < b.targetCritics.size(); ++i)
            m_target.array() =
                m_target.array().min(m_wsQT[std::size_t(b.targetCritics[i])].output().array());
    }
    m_target.array() -= alpha * m_sampleNext.logProb.array();
    m_target.array() =
        b.reward.array() + Scalar(m_config.gamma) * b.notDone.array() * m_target.array();
    for (int k = 0; k < critics(); ++k) {
        auto& d = m_wsQ[k].outputGrad();
        d = m_wsQ[k].output() - m_target;
        out.critic += d.squaredNorm() * invB;
        d *= Scalar(2) * invB;
    }

    // Critic step, target update, then the critics (as stepped) at (s, ã).
    auto criticStep = [&](int k) {
        m_q[k].backward(m_sa, m_wsQ[k], m_gQ[k].data(), nullptr);
        if (apply) {
            m_optQ[k].step(m_q[k].params().data(), m_gQ[k].data());
            polyak(m_qTarget[k], m_q[k]);
        }
        setMasks(b, k, 2, m_wsQPi[k]);
        m_q[k].forward(m_sPi, m_wsQPi[k]);
    };
    forCritics(pair, criticStep);

    if (critics() == 2) {
        // Actor loss mean(α log π − min_k Q_k); the gradient of the min goes to
        // the smaller critic of each sample.
        const auto& q0 = m_wsQPi[0].output();
        const auto& q1 = m_wsQPi[1].output();
        out.actor = (alpha * m_samplePi.logProb - q0.array().min(q1.array())).sum() * invB;
        m_wsQPi[0].outputGrad().array() =
            (q0.array() <= q1.array()).template cast<Scalar>() * -invB;
        m_wsQPi[1].outputGrad().array() = -invB - m_wsQPi[0].outputGrad().array();
    } else {
        // REDQ's policy objective: mean(α log π − (1/N) Σ_k Q_k).
        const Scalar invN = Scalar(1) / Scalar(critics());
        Scalar qSum = 0;
        for (int k = 0; k < critics(); ++k) {
            qSum += m_wsQPi[k].output().sum();
            m_wsQPi[k].outputGrad().setConstant(-invB * invN);
        }
        out.actor = (alpha * m_samplePi.logProb.sum() - qSum * invN) * invB;
    }
    forCritics(pair, [&](int k) { m_q[k].backward(m_sPi, m_wsQPi[k], nullptr, &m_dInput[k]); });
    m_dLossDa = m_dInput[0].bottomRows(m_actDim);
    for (int k = 1; k < critics(); ++k)
        m_dLossDa += m_dInput[k].bottomRows(m_actDim);
    actorStep(b, m_dLossDa, alpha, apply, pair);
    return out;
}

template <typename Scalar>
SacLosses<Scalar> SacCore<Scalar>::stepValue(const SacBatch<Scalar>& b, bool apply,
                                             ParallelPair& pair) {
    SacLosses<Scalar> out;
    const Scalar alpha = std::exp(m_logAlpha);
    const Scalar invB = Scalar(1) / Scalar(m_batch);
    out.alpha = alpha;

    pair.run(
        [&] {
            m_vTarget.forward(b.nextObs, m_wsVT);
            m_v.forward(b.obs, m_wsV);
        },
        [&] {
            m_actor.forward(b.obs, m_wsPi);
            m_samplePi.sample(m_wsPi.output(), b.noise, m_logStdMin, m_logStdMax);
        });
    buildInputs(b);
    auto criticForward = [&](int k) {
        setMasks(b, k, 1, m_wsQ[k]);
        m_q[k].forward(m_sa, m_wsQ[k]);
        setMasks(b, k, 2, m_wsQPi[k]);
        m_q[k].forward(m_sPi, m_wsQPi[k]);
    };
    pair.run([&] { criticForward(0); }, [&] { criticForward(1); });

    // Q target r + γ (1 − d) V̄(s'); V target min_k Q_k(s, ã) − α log π(ã|s).
    m_target.array() =
        b.reward.array() + Scalar(m_config.gamma) * b.notDone.array() * m_wsVT.output().array();
    for (int k = 0; k < 2; ++k) {
        auto& d = m_wsQ[k].outputGrad();
        d = m_wsQ[k].output() - m_target;
        out.critic += d.squaredNorm() * invB;
        d *= Scalar(2) * invB;
    }
    const auto& q0 = m_wsQPi[0].output();
    const auto& q1 = m_wsQPi[1].output();
    auto& dv = m_wsV.outputGrad();
    dv.array() = m_wsV.output().array() - (q0.array().min(q1.array()) - alpha * m_samplePi.logProb);
    out.value = dv.squaredNorm() * invB;
    dv *= Scalar(2) * invB;
    // The policy loss of this lineage uses Q1 only.
    out.actor = (alpha * m_samplePi.logProb - q0.array()).sum() * invB;
    m_wsQPi[0].outputGrad().setConstant(-invB);

    // All gradients at the parameters before the step, as the original
    // implementation applied them together.
    pair.run(
        [&] {
            m_q[0].backward(m_sPi, m_wsQPi[0], nullptr, &m_dInput[0]);
            m_q[0].backward(m_sa, m_wsQ[0], m_gQ[0].data(), nullptr);
            if (apply)
                m_optQ[0].step(m_q[0].params().data(), m_gQ[0].data());
        },
        [&] {
            m_q[1].backward(m_sa, m_wsQ[1], m_gQ[1].data(), nullptr);
            m_v.backward(b.obs, m_wsV, m_gV.data(), nullptr);
            if (apply) {
                m_optQ[1].step(m_q[1].params().data(), m_gQ[1].data());
                m_optV.step(m_v.params().data(), m_gV.data());
                polyak(m_vTarget, m_v);
            }
        });
    m_dLossDa = m_dInput[0].bottomRows(m_actDim);
    actorStep(b, m_dLossDa, alpha, apply, pair);
    return out;
}

template <typename Scalar>
void SacCore<Scalar>::actorStep(const SacBatch<Scalar>& b, const Mat& dLossDa, Scalar alpha,
                                bool apply, ParallelPair& pair) {
    const Scalar invB = Scalar(1) / Scalar(m_batch);
    m_samplePi.backward(dLossDa, alpha * invB, b.noise, m_wsPi.outputGrad());
    if (pair.twoThreads() && m_actor.maxWidth() >= kPairedBackwardWidth)
        m_actor.backward(
            b.obs, m_wsPi, m_gActor.data(), nullptr,
            [&](auto&& weightGrad, auto&& inputGrad) { pair.run(weightGrad, inputGrad); });
    else
        m_actor.backward(b.obs, m_wsPi, m_gActor.data(), nullptr);
    if (apply && m_learnActor)
        m_optActor.step(m_actor.params().data(), m_gActor.data());
}

template <typename Scalar>
void SacCore<Scalar>::alphaStep(SacLosses<Scalar>& out, bool apply) {
    const Scalar meanLogProb = m_samplePi.logProb.sum() / Scalar(m_batch);
    const Scalar gap = meanLogProb + Scalar(m_config.effectiveTargetEntropy());
    out.entropy = -meanLogProb;
    out.alphaLoss = -m_logAlpha * gap;
    m_gLogAlpha = -gap;
    if (!apply)
        return;
    m_optAlpha.step(&m_logAlpha, &m_gLogAlpha);
    if (m_config.alphaMin > 0)
        m_logAlpha = std::max(m_logAlpha, Scalar(std::log(double(m_config.alphaMin))));
}

template class SacCore<float>;
template class SacCore<double>;

} // namespace cotilt::agent
