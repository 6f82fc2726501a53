#pragma once
// A dense multilayer perceptron with hand-written batched forward and backward
// passes. Templated on the scalar so the code the learner runs (float) is the
// code the gradient tests check (double).
//
// Layout: a batch is a matrix with one column per sample (features × batch).
// All parameters live in one contiguous vector (per layer: W, out × in,
// column-major, then b), each block aligned, so Adam, polyak averaging and
// checkpoints are single loops over one array and no update allocates.

#include "cotilt/agent/rng.h"
#include "cotilt/agent/sac_config.h"

#include "cotilt/agent/eigen.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace cotilt::agent {

template <typename Scalar>
class Mlp {
public:
    using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
    using MatMap = Eigen::Map<Mat, Eigen::AlignedMax>;
    using ConstMatMap = Eigen::Map<const Mat, Eigen::AlignedMax>;
    using VecMap = Eigen::Map<Vec, Eigen::AlignedMax>;
    using ConstVecMap = Eigen::Map<const Vec, Eigen::AlignedMax>;
    using ConstRef = Eigen::Ref<const Mat>;

    // Per-batch buffers of one forward/backward pass: act[k] is the output of
    // layer k (after its activation; the last layer is linear), delta[k] the loss
    // gradient with respect to layer k's pre-activation.
    struct Workspace {
        std::vector<Mat> act;
        std::vector<Mat> delta;
        Mat& output() { return act.back(); }
        const Mat& output() const { return act.back(); }
        // Set this to dLoss/dOutput before backward().
        Mat& outputGrad() { return delta.back(); }
        int batch() const { return act.empty() ? 0 : static_cast<int>(act.back().cols()); }
    };

    Mlp() = default;
    // sizes = {inputs, hidden..., outputs}; the activation applies to hidden layers.
    Mlp(std::vector<int> sizes, Activation activation)
        : m_sizes(std::move(sizes))
        , m_act(activation) {
        if (m_sizes.size() < 2)
            throw std::invalid_argument("Mlp: needs at least an input and an output size");
        for (int s : m_sizes)
            if (s <= 0)
                throw std::invalid_argument("Mlp: layer sizes must be positive");
        Eigen::Index offset = 0;
        for (int k = 0; k < layers(); ++k) {
            m_wOffset.push_back(offset);
            offset = padded(offset + Eigen::Index(m_sizes[k + 1]) * m_sizes[k]);
            m_bOffset.push_back(offset);
            offset = padded(offset + m_sizes[k + 1]);
        }
        m_params = Vec::Zero(offset);
    }

    int layers() const { return static_cast<int>(m_sizes.size()) - 1; }
    int inputSize() const { return m_sizes.front(); }
    int outputSize() const { return m_sizes.back(); }
    int maxWidth() const {
        int w = 0;
        for (int s : m_sizes)
            w = std::max(w, s);
        return w;
    }
    const std::vector<int>& sizes() const { return m_sizes; }
    Activation activation() const { return m_act; }

    // The flat parameter vector (padding entries stay zero) and its length.
    Vec& params() { return m_params; }
    const Vec& params() const { return m_params; }
    Eigen::Index paramCount() const { return m_params.size(); }

    // Views of layer k's weights and bias inside any flat vector laid out like
    // params() (the parameters themselves, a gradient, an Adam moment).
    MatMap weights(Scalar* flat, int k) const {
        return MatMap(flat + m_wOffset[k], m_sizes[k + 1], m_sizes[k]);
    }
    ConstMatMap weights(const Scalar* flat, int k) const {
        return ConstMatMap(flat + m_wOffset[k], m_sizes[k + 1], m_sizes[k]);
    }
    VecMap bias(Scalar* flat, int k) const { return VecMap(flat + m_bOffset[k], m_sizes[k + 1]); }
    ConstVecMap bias(const Scalar* flat, int k) const {
        return ConstVecMap(flat + m_bOffset[k], m_sizes[k + 1]);
    }
    MatMap weights(int k) { return weights(m_params.data(), k); }
    ConstMatMap weights(int k) const { return weights(m_params.data(), k); }
    VecMap bias(int k) { return bias(m_params.data(), k); }
    ConstVecMap bias(int k) const { return bias(m_params.data(), k); }

    void initialize(Rng& rng, WeightInit init) {
        m_params.setZero();
        for (int k = 0; k < layers(); ++k) {
            const double fanIn = m_sizes[k], fanOut = m_sizes[k + 1];
            double wBound = 1.0 / std::sqrt(fanIn), bBound = wBound;
            if (init == WeightInit::XavierUniform) {
                wBound = std::sqrt(6.0 / (fanIn + fanOut));
                bBound = 0;
            } else if (init == WeightInit::HeUniform) {
                wBound = std::sqrt(6.0 / fanIn);
                bBound = 0;
            }
            auto w = weights(k);
            for (Eigen::Index j = 0; j < w.cols(); ++j)
                for (Eigen::Index i = 0; i < w.rows(); ++i)
                    w(i, j) = static_cast<Scalar>((2 * rng.uniform01() - 1) * wBound);
            auto b = bias(k);
            for (Eigen::Index i = 0; i < b.size(); ++i)
                b(i) = static_cast<Scalar>((2 * rng.uniform01() - 1) * bBound);
        }
    }

    void resize(Workspace& ws, int batch) const {
        ws.act.resize(layers());
        ws.delta.resize(layers());
        for (int k = 0; k < layers(); ++k) {
            ws.act[k].resize(m_sizes[k + 1], batch);
            ws.delta[k].resize(m_sizes[k + 1], batch);
        }
    }

    // x: inputSize × batch (batch = the workspace's). Result in ws.output().
    void forward(const ConstRef& x, Workspace& ws) const {
        for (int k = 0; k < layers(); ++k) {
            Mat& a = ws.act[k];
            if (k == 0)
                a.noalias() = weights(0) * x;
            else
                a.noalias() = weights(k) * ws.act[k - 1];
            // Bias and activation as separate statements: fused into one
            // expression Eigen does not vectorise the activation.
            a.colwise() += bias(k);
            if (k + 1 < layers())
                activate(a);
        }
    }

    // Backpropagates ws.outputGrad() through the pass forward(x, ws) left in ws.
    // grad (laid out like params(), may be nullptr): receives dLoss/dparams
    // (overwritten). dx (may be nullptr): receives dLoss/dx.
    void backward(const ConstRef& x, Workspace& ws, Scalar* grad, Mat* dx) const {
        backward(x, ws, grad, dx, [](auto&& a, auto&& b) {
            a();
            b();
        });
    }

    // The same, handing each layer's two independent products (its weight
    // gradient, and the gradient passed to the layer below) to run(a, b), which
    // may run them side by side. The results do not depend on how run runs them.
    template <typename Run>
    void backward(const ConstRef& x, Workspace& ws, Scalar* grad, Mat* dx, Run&& run) const {
        for (int k = layers() - 1; k >= 0; --k) {
            const Mat& dz = ws.delta[k];
            auto weightGrad = [&] {
                if (!grad)
                    return;
                if (k == 0)
                    weights(grad, 0).noalias() = dz * x.transpose();
                else
                    weights(grad, k).noalias() = dz * ws.act[k - 1].transpose();
                bias(grad, k).noalias() = dz.rowwise().sum();
            };
            auto inputGrad = [&] {
                if (k > 0) {
                    Mat& prev = ws.delta[k - 1];
                    prev.noalias() = weights(k).transpose() * dz;
                    multiplyByDerivative(prev, ws.act[k - 1]);
                } else if (dx) {
                    dx->noalias() = weights(0).transpose() * dz;
                }
            };
            run(weightGrad, inputGrad);
        }
    }

    // One state, no allocation: x has inputSize values, out outputSize values;
    // scratch holds at least 2·maxWidth() values.
    void forwardSingle(const Scalar* x, Scalar* out, Scalar* scratch) const {
        const int w = maxWidth();
        const Scalar* in = x;
        for (int k = 0; k < layers(); ++k) {
            const bool last = k + 1 == layers();
            Scalar* dst = last ? out : scratch + (k % 2) * w;
            Eigen::Map<Vec> y(dst, m_sizes[k + 1]);
            y.noalias() = weights(k) * Eigen::Map<const Vec>(in, m_sizes[k]);
            y += bias(k);
            if (!last) {
                if (m_act == Activation::Tanh)
                    y = y.array().tanh();
                else
                    y = y.cwiseMax(Scalar(0));
            }
            in = dst;
        }
    }

    template <typename Other>
    Mlp<Other> cast() const {
        Mlp<Other> m(m_sizes, m_act);
        m.params() = m_params.template cast<Other>();
        return m;
    }

private:
    static Eigen::Index padded(Eigen::Index n) { return (n + 15) / 16 * 16; }

    void activate(Mat& a) const {
        if (m_act == Activation::Tanh)
            a = a.array().tanh();
        else
            a = a.cwiseMax(Scalar(0));
    }
    // d ⊙= f'(z), from the activation's output a = f(z).
    void multiplyByDerivative(Mat& d, const Mat& a) const {
        if (m_act == Activation::Tanh)
            d.array() *= Scalar(1) - a.array().square();
        else
            d.array() = (a.array() > Scalar(0)).select(d.array(), Scalar(0));
    }

    std::vector<int> m_sizes;
    Activation m_act = Activation::Tanh;
    std::vector<Eigen::Index> m_wOffset, m_bOffset;
    Vec m_params;
};

} // namespace cotilt::agent
