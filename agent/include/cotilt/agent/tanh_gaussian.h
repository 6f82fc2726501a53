#pragma once
// The tanh-squashed Gaussian policy head: a = tanh(u), u = μ + σ·ε, ε ~ N(0, 1),
// log σ clamped to [logStdMin, logStdMax]. Its log-density in action space is
//   log π(a) = Σ [ −ε²/2 − log σ − ½ log 2π − log(1 − tanh² u) ],
// with log(1 − tanh² u) = 2 (log 2 − |u| − log1p(e^{−2|u|})), which stays finite
// where 1 − tanh² u rounds to zero.

#include "cotilt/agent/eigen.h"

#include <cmath>

namespace cotilt::agent {

template <typename Scalar>
Scalar logOneMinusTanhSquared(Scalar u) {
    const Scalar au = std::abs(u);
    return Scalar(2) * (Scalar(M_LN2) - au - std::log1p(std::exp(Scalar(-2) * au)));
}

// log π of one action component, given the pre-squash value u and log σ.
template <typename Scalar>
Scalar tanhGaussianLogProb(Scalar mean, Scalar logStd, Scalar u) {
    const Scalar eps = (u - mean) / std::exp(logStd);
    return Scalar(-0.5) * eps * eps - logStd - Scalar(0.5 * std::log(2 * M_PI)) -
           logOneMinusTanhSquared(u);
}

// Batched sampling from the actor's raw output (2·actDim × B: mean rows, then
// log σ rows) with given noise eps (actDim × B). Keeps what the backward pass needs.
template <typename Scalar>
struct TanhGaussianSample {
    using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    using Arr = Eigen::Array<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    using RowArr = Eigen::Array<Scalar, 1, Eigen::Dynamic>;

    Mat action;        // a = tanh(u), actDim × B
    Arr stdDev;        // σ after the clamp
    Arr logStdInRange; // 1 where the clamp passed the raw log σ through (its gradient), else 0
    Arr scratch;       // |u|, then log(1 − tanh² u)
    RowArr logProb;    // 1 × B

    void resize(int actDim, int batch) {
        action.resize(actDim, batch);
        stdDev.resize(actDim, batch);
        logStdInRange.resize(actDim, batch);
        scratch.resize(actDim, batch);
        logProb.resize(1, batch);
    }

    template <typename Raw, typename Eps>
    void sample(const Raw& raw, const Eps& eps, Scalar logStdMin, Scalar logStdMax) {
        const Eigen::Index d = action.rows();
        auto mean = raw.topRows(d).array();
        auto logStdRaw = raw.bottomRows(d).array();
        logStdInRange = (logStdRaw >= logStdMin && logStdRaw <= logStdMax).template cast<Scalar>();
        // stdDev holds the clamped log σ first, then σ.
        stdDev = logStdRaw.max(logStdMin).min(logStdMax);
        logProb = (Scalar(-0.5) * eps.array().square() - stdDev).colwise().sum() -
                  Scalar(0.5 * std::log(2 * M_PI)) * Scalar(d);
        stdDev = stdDev.exp();
        action.array() = mean + stdDev * eps.array(); // u, for now
        scratch = action.array().abs();
        scratch = Scalar(2) * (Scalar(M_LN2) - scratch - (Scalar(-2) * scratch).exp().log1p());
        logProb -= scratch.colwise().sum();
        action = action.array().tanh();
    }

    // dLoss/d(raw output) for loss = Σ_j [ w · log π_j + Σ_i g_ij · a_ij ], where
    // g = dLoss/da (actDim × B) and w is the weight of log π (e.g. α/B). Uses
    // dlogπ/du = 2 tanh u = 2a, du/dμ = 1, du/dlog σ = σ·ε, ∂logπ/∂log σ|ε = −1.
    template <typename G, typename Eps, typename Out>
    void backward(const G& dLossDa, Scalar logProbWeight, const Eps& eps, Out& dRaw) const {
        const Eigen::Index d = action.rows();
        auto a = action.array();
        auto du = dRaw.topRows(d).array();
        du = dLossDa.array() * (Scalar(1) - a.square()) + Scalar(2) * logProbWeight * a;
        dRaw.bottomRows(d).array() = (du * stdDev * eps.array() - logProbWeight) * logStdInRange;
    }
};

} // namespace cotilt::agent
