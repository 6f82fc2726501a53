#pragma once
// Adam with PyTorch's update equations (torch.optim.Adam, no weight decay,
// no amsgrad), over one flat parameter array.

#include "cotilt/agent/eigen.h"

#include <cmath>
#include <cstdint>

namespace cotilt::agent {

struct AdamSettings {
    double lr = 1e-3;
    double beta1 = 0.9;
    double beta2 = 0.999;
    double eps = 1e-8;
};

template <typename Scalar>
class Adam {
public:
    using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

    Adam() = default;
    Adam(Eigen::Index n, const AdamSettings& s)
        : m_s(s)
        , m_m(Vec::Zero(n))
        , m_v(Vec::Zero(n)) {}

    // m ← β1·m + (1−β1)·g;  v ← β2·v + (1−β2)·g²;
    // p ← p − (lr / (1−β1^t)) · m / (√v / √(1−β2^t) + ε)
    void step(Scalar* params, const Scalar* grad) {
        ++m_t;
        const double bc1 = 1 - std::pow(m_s.beta1, double(m_t));
        const double bc2 = 1 - std::pow(m_s.beta2, double(m_t));
        const Scalar stepSize = Scalar(m_s.lr / bc1);
        const Scalar invSqrtBc2 = Scalar(1 / std::sqrt(bc2));
        // 1 − β in double: 1 − 0.999f would be off by 1e-5 relative.
        const Scalar b1 = Scalar(m_s.beta1), b2 = Scalar(m_s.beta2), eps = Scalar(m_s.eps);
        const Scalar c1 = Scalar(1 - m_s.beta1), c2 = Scalar(1 - m_s.beta2);
        const Eigen::Index n = m_m.size();
        Eigen::Map<Vec> p(params, n);
        Eigen::Map<const Vec> g(grad, n);
        m_m.array() = b1 * m_m.array() + c1 * g.array();
        m_v.array() = b2 * m_v.array() + c2 * g.array().square();
        p.array() -= stepSize * m_m.array() / (m_v.array().sqrt() * invSqrtBc2 + eps);
    }

    std::uint64_t steps() const { return m_t; }
    const Vec& firstMoment() const { return m_m; }
    const Vec& secondMoment() const { return m_v; }
    Vec& firstMoment() { return m_m; }
    Vec& secondMoment() { return m_v; }
    void setSteps(std::uint64_t t) { m_t = t; }
    const AdamSettings& settings() const { return m_s; }
    void setLearningRate(double lr) { m_s.lr = lr; }

private:
    AdamSettings m_s;
    Vec m_m, m_v;
    std::uint64_t m_t = 0;
};

} // namespace cotilt::agent
