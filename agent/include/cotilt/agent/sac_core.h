#pragma once
// The SAC update itself, templated on the scalar: SacAgent runs SacCore<float>;
// the gradient tests run SacCore<double> on the same code with finite
// differences. No replay buffer, no RNG: a step gets a batch that already
// holds the transitions and the policy noise.

#include "cotilt/agent/adam.h"
#include "cotilt/agent/mlp.h"
#include "cotilt/agent/parallel_pair.h"
#include "cotilt/agent/sac_config.h"
#include "cotilt/agent/tanh_gaussian.h"

#include "cotilt/agent/eigen.h"

#include <cmath>
#include <vector>

namespace cotilt::agent {

// One column per transition. noise / noiseNext: the ε of the policy samples at
// s and at s'. notDone: the weight of the bootstrap, γ·notDone·Q̄(s', a') (1 − done;
// γ^(m−1)(1 − done) for an m-step return). dropout (SacConfig::criticDropout >
// 0 only): the critics' masks, 0 or 1/(1 − rate), one per critic k, pass p and
// hidden layer l at dropoutIndex(k, p, l); pass 0: the target critic at (s', a')
// (TwinQ), 1: the critic at (s, a), 2: the critic at (s, ã). targetCritics
// (SacConfig::targetSubset < criticEnsemble only): the target critics whose
// min forms the target, distinct indices; empty: all of them.
template <typename Scalar>
struct SacBatch {
    using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    Mat obs, action, nextObs, reward, notDone, noise, noiseNext;
    std::vector<Mat> dropout;
    std::vector<int> targetCritics;

    static int dropoutIndex(int critic, int pass, int layer, int hiddenLayers) {
        return (critic * 3 + pass) * hiddenLayers + layer;
    }
    void resizeDropout(const std::vector<int>& hidden, int batch, int critics = 2) {
        const int h = static_cast<int>(hidden.size());
        dropout.resize(static_cast<std::size_t>(critics * 3 * h));
        for (int k = 0; k < critics; ++k)
            for (int p = 0; p < 3; ++p)
                for (int l = 0; l < h; ++l)
                    dropout[static_cast<std::size_t>(dropoutIndex(k, p, l, h))].setOnes(
                        hidden[static_cast<std::size_t>(l)], batch);
    }

    void resize(int obsDim, int actDim, int batch) {
        obs.resize(obsDim, batch);
        nextObs.resize(obsDim, batch);
        action.resize(actDim, batch);
        reward.resize(1, batch);
        notDone.resize(1, batch);
        noise.resize(actDim, batch);
        noiseNext.resize(actDim, batch);
    }
    int size() const { return static_cast<int>(obs.cols()); }
};

template <typename Scalar>
struct SacLosses {
    Scalar critic = 0;    // Σ_k mean((Q_k(s, a) − y)²)
    Scalar value = 0;     // ValueNetwork: mean((V(s) − (min_k Q_k(s, ã) − α log π(ã|s)))²)
    Scalar actor = 0;     // mean(α log π(ã|s) − Q(s, ã)), Q = min_k Q_k (TwinQ; the
                          // mean of the ensemble when it has more than 2) or Q1
    Scalar alpha = 0;     // α used by this step
    Scalar alphaLoss = 0; // −log α · mean(log π(ã|s) + target entropy)
    Scalar entropy = 0;   // −mean(log π(ã|s))
};

template <typename Scalar>
class SacCore {
public:
    using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
    using Net = Mlp<Scalar>;

    // Networks initialised from rng (actor, then the critics, then V); targets
    // start as copies.
    SacCore(const SacConfig& config, Rng& rng);

    // One update on the batch (batch size = config's): critic step (and V step),
    // actor step, α step (if learnAlpha), target update. With applySteps false
    // nothing changes: the losses and gradients at the current parameters are
    // left in the gradient accessors (the actor's gradient then is with respect
    // to the current critics, not the stepped ones). learnActor false: the
    // actor's gradient is computed but not applied.
    SacLosses<Scalar> step(const SacBatch<Scalar>& batch, bool applySteps, bool learnAlpha,
                           ParallelPair& pair, bool learnActor = true);

    const SacConfig& config() const { return m_config; }
    bool hasValueNetwork() const { return m_config.variant == SacVariant::ValueNetwork; }
    int critics() const { return static_cast<int>(m_q.size()); } // SacConfig::criticEnsemble

    Net& actor() { return m_actor; }
    Net& critic(int k) { return m_q[k]; }
    Net& criticTarget(int k) { return m_qTarget[k]; } // TwinQ only: k < critics()
    Net& value() { return m_v; }                      // ValueNetwork only
    Net& valueTarget() { return m_vTarget; }          // ValueNetwork only
    const Net& actor() const { return m_actor; }
    const Net& critic(int k) const { return m_q[k]; }
    const Net& criticTarget(int k) const { return m_qTarget[k]; }
    const Net& value() const { return m_v; }
    const Net& valueTarget() const { return m_vTarget; }

    const Vec& actorGrad() const { return m_gActor; }
    const Vec& criticGrad(int k) const { return m_gQ[k]; }
    const Vec& valueGrad() const { return m_gV; }
    Scalar logAlphaGrad() const { return m_gLogAlpha; }

    Adam<Scalar>& actorOptimizer() { return m_optActor; }
    Adam<Scalar>& criticOptimizer(int k) { return m_optQ[k]; }
    Adam<Scalar>& valueOptimizer() { return m_optV; }
    Adam<Scalar>& alphaOptimizer() { return m_optAlpha; }
    const Adam<Scalar>& actorOptimizer() const { return m_optActor; }
    const Adam<Scalar>& criticOptimizer(int k) const { return m_optQ[k]; }
    const Adam<Scalar>& valueOptimizer() const { return m_optV; }
    const Adam<Scalar>& alphaOptimizer() const { return m_optAlpha; }

    Scalar logAlpha() const { return m_logAlpha; }
    void setLogAlpha(Scalar v) { m_logAlpha = v; }
    Scalar alpha() const { return std::exp(m_logAlpha); }

private:
    void buildInputs(const SacBatch<Scalar>& b);
    // The batch's dropout masks of critic k, pass p into ws (criticDropout > 0).
    void setMasks(const SacBatch<Scalar>& b, int k, int pass, typename Net::Workspace& ws) const;
    void polyak(Net& target, const Net& source) const;
    // f(k) for every critic k, the even ones on one thread and the odd ones on
    // the other (two critics: one each, as the twin update always did).
    template <typename F>
    void forCritics(ParallelPair& pair, F&& f) {
        const int n = critics();
        pair.run(
            [&] {
                for (int k = 0; k < n; k += 2)
                    f(k);
            },
            [&] {
                for (int k = 1; k < n; k += 2)
                    f(k);
            });
    }
    SacLosses<Scalar> stepTwinQ(const SacBatch<Scalar>& b, bool apply, ParallelPair& pair);
    SacLosses<Scalar> stepValue(const SacBatch<Scalar>& b, bool apply, ParallelPair& pair);
    void actorStep(const SacBatch<Scalar>& b, const Mat& dLossDa, Scalar alpha, bool apply,
                   ParallelPair& pair);
    void alphaStep(SacLosses<Scalar>& losses, bool apply);

    SacConfig m_config;
    int m_obsDim, m_actDim, m_batch;
    Scalar m_logStdMin, m_logStdMax;

    // The critics, their targets, gradients and optimisers: criticEnsemble each
    // (the targets: TwinQ only).
    std::vector<Net> m_q, m_qTarget;
    std::vector<Vec> m_gQ;
    std::vector<Adam<Scalar>> m_optQ;
    Net m_actor, m_v, m_vTarget;
    Vec m_gActor, m_gV;
    Adam<Scalar> m_optActor, m_optV, m_optAlpha;
    Scalar m_logAlpha = 0, m_gLogAlpha = 0;
    bool m_learnActor = true; // this step's learnActor

    // Workspaces, all sized once: the policy at s' and at s, the target critics
    // at (s', a'), the critics at (s, a) and at (s, ã), V at s and target V at s'.
    std::vector<typename Net::Workspace> m_wsQT, m_wsQ, m_wsQPi;
    typename Net::Workspace m_wsPiNext, m_wsPi, m_wsV, m_wsVT;
    TanhGaussianSample<Scalar> m_sampleNext, m_samplePi;
    Mat m_saNext, m_sa, m_sPi; // critic inputs [s'; a'], [s; a], [s; ã]
    Mat m_target;              // 1 × B regression target
    std::vector<Mat> m_dInput; // dLoss/d[s; ã] through each critic
    Mat m_dLossDa;             // actDim × B
};

extern template class SacCore<float>;
extern template class SacCore<double>;

} // namespace cotilt::agent
