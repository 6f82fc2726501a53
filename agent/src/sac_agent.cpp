#include "cotilt/agent/sac_agent.h"

#include "checkpoint_io.h"
#include "cotilt/agent/observation_normalizer.h"
#include "cotilt/agent/replay_buffer.h"
#include "cotilt/agent/sac_core.h"
#include "policy_act.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <optional>

namespace cotilt::agent {

namespace {

constexpr char kMagic[8] = {'C', 'O', 'T', 'I', 'L', 'T', 'S', 'C'};
constexpr std::size_t kHeaderBytes = sizeof(kMagic) + 4 + 8 + 8; // magic, version, length, checksum

const SacConfig& validated(const SacConfig& c) {
    c.validate();
    return c;
}

std::string joinSizes(const std::vector<int>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (i > 0)
            s += ',';
        s += std::to_string(v[i]);
    }
    return s;
}

} // namespace

struct SacAgent::Impl {
    SacConfig config;
    Rng rng;
    SacCore<float> core;
    ReplayBuffer replay;
    ObservationNormalizer normalizer;
    PolicySnapshot::Normalizer normView;
    ParallelPair pair;
    SacBatch<float> batch;
    std::vector<float> actScratch;
    std::vector<int> criticOrder; // REDQ: the shuffle that draws the target's subset
    std::uint64_t updates = 0;
    bool rewardSeen = false;
    bool rewardLearned = false; // an update has run with rewardSeen
    // SacConfig::testActorTau > 0: the average of the actor's weights that
    // gives the deterministic actions.
    std::optional<Mlp<float>> testActor;

    explicit Impl(const SacConfig& c)
        : config(validated(c))
        , rng(c.seed)
        , core(c, rng)
        , replay(c.obsDim, c.actDim, c.replayCapacity)
        , normalizer(c.obsDim, c.obsClip)
        , pair(c.threads == 2) {
        batch.resize(c.obsDim, c.actDim, c.batchSize);
        if (c.criticDropout > 0.0f)
            batch.resizeDropout(c.hidden, c.batchSize, c.criticEnsemble);
        criticOrder.reserve(std::size_t(c.criticEnsemble));
        batch.targetCritics.reserve(std::size_t(c.targetSubset));
        actScratch.resize(detail::policyScratchSize(core.actor()));
        if (c.testActorTau > 0.0f)
            testActor = core.actor();
        refreshNormView();
    }

    // After a step of the actor: avg ← (1 − τ)·avg + τ·actor.
    void averageActor() {
        const float tau = config.testActorTau;
        testActor->params().array() =
            testActor->params().array() * (1.0f - tau) + core.actor().params().array() * tau;
    }

    const Mlp<float>& deterministicActor() const { return testActor ? *testActor : core.actor(); }

    void refreshNormView() {
        normView.clip = config.obsClip;
        if (!config.obsScale.empty()) {
            normView.enabled = true;
            normView.mean.assign(std::size_t(config.obsDim), 0.0f);
            normView.invStd = config.obsScale;
            return;
        }
        normView.enabled = config.normalizeObservations;
        normView.mean = normalizer.meanF();
        normView.invStd = normalizer.invStdF();
    }

    // SacConfig::resetInterval: fresh networks and optimisers from the agent's
    // RNG; the replay buffer, α and α's optimiser stay.
    void resetNetworks() {
        const float logAlpha = core.logAlpha();
        const Adam<float> alphaOpt = core.alphaOptimizer();
        core = SacCore<float>(config, rng);
        core.setLogAlpha(logAlpha);
        core.alphaOptimizer() = alphaOpt;
        if (testActor)
            testActor = core.actor(); // an average across a reset mixes unrelated networks
    }

    bool actsRandomly() const { return config.randomUntilFirstReward && !rewardSeen; }
    bool policyActsRandomly() const { return config.randomUntilFirstReward && !rewardLearned; }

    // The networks' inputs: the policy snapshots' transform (normView), batched.
    void normalize(Eigen::MatrixXf& m) const {
        Eigen::Map<const Eigen::VectorXf> mean(normView.mean.data(), config.obsDim);
        Eigen::Map<const Eigen::VectorXf> invStd(normView.invStd.data(), config.obsDim);
        m.colwise() -= mean;
        m.array().colwise() *= invStd.array();
        m = m.cwiseMax(-config.obsClip).cwiseMin(config.obsClip);
    }

    void sampleBatch() {
        const int od = config.obsDim, ad = config.actDim;
        for (int j = 0; j < config.batchSize; ++j) {
            const std::size_t i = replay.sampleIndex(rng);
            // Plain loops: a few floats each, where a memcpy call costs more than the copy.
            const float* so = replay.obs(i);
            const float* sa = replay.action(i);
            float* dobs = batch.obs.col(j).data();
            float* dnext = batch.nextObs.col(j).data();
            float* dact = batch.action.col(j).data();
            // n-step (1: the stored transition itself). The core's target is
            // reward + γ·notDone·Q(s'), so notDone carries γ^(m−1).
            const ReplayBuffer::NStep ns =
                config.nStep > 1
                    ? replay.nStepReturn(i, config.nStep, config.gamma)
                    : ReplayBuffer::NStep{replay.reward(i), 1.0f, replay.done(i), i, 1};
            const float* sn = replay.nextObs(ns.last);
            for (int d = 0; d < od; ++d) {
                dobs[d] = so[d];
                dnext[d] = sn[d];
            }
            for (int d = 0; d < ad; ++d)
                dact[d] = sa[d];
            batch.reward(0, j) = ns.reward;
            batch.notDone(0, j) = ns.done ? 0.0f : ns.discount;
        }
        if (normView.enabled) {
            normalize(batch.obs);
            normalize(batch.nextObs);
        }
        rng.fillNormal(batch.noiseNext.data(), std::size_t(batch.noiseNext.size()));
        rng.fillNormal(batch.noise.data(), std::size_t(batch.noise.size()));
        if (config.criticDropout > 0.0f) {
            const double rate = config.criticDropout;
            const float keep = float(1.0 / (1.0 - rate));
            for (auto& m : batch.dropout)
                for (Eigen::Index i = 0; i < m.size(); ++i)
                    m.data()[i] = rng.uniform01() < rate ? 0.0f : keep;
        }
        // REDQ's subset of the target critics: targetSubset distinct ones (a
        // partial Fisher–Yates shuffle); none drawn when all of them are used.
        if (config.targetSubset < config.criticEnsemble) {
            std::vector<int>& all = criticOrder; // sized once: no allocation per update
            all.resize(std::size_t(config.criticEnsemble));
            for (int k = 0; k < config.criticEnsemble; ++k)
                all[std::size_t(k)] = k;
            for (int i = 0; i < config.targetSubset; ++i) {
                const auto j = std::size_t(i) +
                               std::size_t(rng.below(std::uint64_t(config.criticEnsemble - i)));
                std::swap(all[std::size_t(i)], all[j]);
            }
            batch.targetCritics.assign(all.begin(), all.begin() + config.targetSubset);
        }
    }

    // The networks in checkpoint order, with their optimisers (nullptr: a target).
    template <typename F>
    void forEachNetwork(F&& f) {
        f("actor", core.actor(), &core.actorOptimizer());
        for (int k = 0; k < core.critics(); ++k)
            f(("critic " + std::to_string(k + 1)).c_str(), core.critic(k),
              &core.criticOptimizer(k));
        if (core.hasValueNetwork()) {
            f("value network", core.value(), &core.valueOptimizer());
            f("target value network", core.valueTarget(), nullptr);
        } else {
            for (int k = 0; k < core.critics(); ++k)
                f(("target critic " + std::to_string(k + 1)).c_str(), core.criticTarget(k),
                  nullptr);
        }
    }

    std::string serialize();
    void deserialize(detail::ByteReader& r, const std::string& path, std::uint32_t version);
    // The file's sizes and settings against this agent's; fails naming the first difference.
    void checkShapes(detail::ByteReader& r, std::uint32_t version) const;
};

SacAgent::SacAgent(const SacConfig& config)
    : m_impl(std::make_unique<Impl>(config)) {}
SacAgent::~SacAgent() = default;
SacAgent::SacAgent(SacAgent&&) noexcept = default;
SacAgent& SacAgent::operator=(SacAgent&&) noexcept = default;

void SacAgent::act(const float* obs, float* action, bool deterministic) {
    Impl& d = *m_impl;
    if (d.policyActsRandomly()) {
        randomAction(d.rng, action, d.config.actDim);
        return;
    }
    detail::policyAct(deterministic ? d.deterministicActor() : d.core.actor(), d.normView,
                      d.config.actDim, d.config.logStdMin, d.config.logStdMax, obs, action,
                      deterministic, d.rng, d.actScratch.data());
}

void SacAgent::addTransition(const float* obs, const float* action, float reward,
                             const float* nextObs, bool done) {
    Impl& d = *m_impl;
    d.replay.add(obs, action, reward, nextObs, done);
    if (reward > d.config.firstRewardThreshold)
        d.rewardSeen = true;
    if (d.config.normalizeObservations) {
        d.normalizer.update(obs);
        d.refreshNormView();
    }
}

UpdateMetrics SacAgent::update() {
    Impl& d = *m_impl;
    if (d.replay.size() == 0)
        throw std::logic_error(
            "SacAgent::update: the replay buffer is empty; add transitions first");
    if (d.config.resetInterval > 0 && d.updates > 0 && d.updates % d.config.resetInterval == 0)
        d.resetNetworks();
    d.sampleBatch();
    const bool random = d.actsRandomly();
    const bool learnActor = !(random && d.config.actorWaitsForFirstReward);
    const SacLosses<float> l = d.core.step(d.batch, true, !random, d.pair, learnActor);
    if (d.testActor && learnActor)
        d.averageActor();
    d.rewardLearned = d.rewardSeen;
    ++d.updates;
    return UpdateMetrics{l.critic + l.value, l.actor, l.alpha, l.alphaLoss, l.entropy};
}

void SacAgent::resetNetworks() {
    m_impl->resetNetworks();
}

std::shared_ptr<const PolicySnapshot> SacAgent::snapshot() const {
    const Impl& d = *m_impl;
    return std::make_shared<const PolicySnapshot>(d.core.actor(), d.normView, d.config.actDim,
                                                  d.config.logStdMin, d.config.logStdMax,
                                                  d.policyActsRandomly(), d.updates, d.testActor);
}

void SacAgent::clearReplay() {
    Impl& d = *m_impl;
    d.replay = ReplayBuffer(d.config.obsDim, d.config.actDim, d.config.replayCapacity);
}

std::size_t SacAgent::replaySize() const {
    return m_impl->replay.size();
}
const ReplayBuffer& SacAgent::replay() const {
    return m_impl->replay;
}
std::uint64_t SacAgent::updateCount() const {
    return m_impl->updates;
}
const SacConfig& SacAgent::config() const {
    return m_impl->config;
}
float SacAgent::alpha() const {
    return m_impl->core.alpha();
}
bool SacAgent::firstRewardSeen() const {
    return m_impl->rewardSeen;
}
bool SacAgent::policyActsRandomly() const {
    return m_impl->policyActsRandomly();
}

// ---- checkpoint ----------------------------------------------------------

std::string SacAgent::Impl::serialize() {
    detail::ByteWriter w;
    // What must match to load: the shapes of everything stored.
    w.put<std::int32_t>(config.obsDim);
    w.put<std::int32_t>(config.actDim);
    w.putArray(config.hidden.data(), config.hidden.size());
    w.put<std::uint8_t>(std::uint8_t(config.activation));
    w.put<std::uint8_t>(std::uint8_t(config.variant));
    w.put<std::uint8_t>(config.normalizeObservations ? 1 : 0);
    w.putArray(config.obsScale.data(), config.obsScale.size()); // version 2
    w.put<std::uint8_t>(config.criticLayerNorm ? 1 : 0);        // version 3
    w.put<std::int32_t>(config.criticEnsemble);                 // version 4
    w.put<std::uint8_t>(testActor ? 1 : 0);                     // version 5
    w.put<std::uint64_t>(config.replayCapacity);

    w.put<std::uint64_t>(updates);
    for (std::uint64_t s : rng.state())
        w.put(s);
    forEachNetwork([&](const char*, Mlp<float>& net, Adam<float>* opt) {
        w.putArray(net.params().data(), std::size_t(net.paramCount()));
        if (opt) {
            w.put<std::uint64_t>(opt->steps());
            w.putArray(opt->firstMoment().data(), std::size_t(opt->firstMoment().size()));
            w.putArray(opt->secondMoment().data(), std::size_t(opt->secondMoment().size()));
        }
    });
    if (testActor) // version 5
        w.putArray(testActor->params().data(), std::size_t(testActor->paramCount()));
    w.put<float>(core.logAlpha());
    const Adam<float>& a = core.alphaOptimizer();
    w.put<std::uint64_t>(a.steps());
    w.put<float>(a.firstMoment()(0));
    w.put<float>(a.secondMoment()(0));
    w.put<std::uint8_t>(rewardSeen ? 1 : 0);
    w.put<std::uint8_t>(rewardLearned ? 1 : 0); // version 6
    w.put<std::uint64_t>(normalizer.count());
    w.putArray(normalizer.mean().data(), normalizer.mean().size());
    w.putArray(normalizer.sumSquares().data(), normalizer.sumSquares().size());
    w.put<std::uint64_t>(replay.size());
    w.put<std::uint64_t>(replay.nextIndex());
    w.putArray(replay.obsData().data(), replay.obsData().size());
    w.putArray(replay.actionData().data(), replay.actionData().size());
    w.putArray(replay.rewardData().data(), replay.rewardData().size());
    w.putArray(replay.nextObsData().data(), replay.nextObsData().size());
    w.putArray(replay.doneData().data(), replay.doneData().size());
    return std::move(w.bytes());
}

void SacAgent::Impl::checkShapes(detail::ByteReader& r, std::uint32_t version) const {
    auto mismatch = [&](const std::string& field, const std::string& file,
                        const std::string& mine) {
        r.fail("made with " + field + " " + file + ", this agent has " + mine +
               " (a checkpoint loads only into an agent of the same sizes)");
    };
    const auto obsDim = r.get<std::int32_t>("obsDim");
    if (obsDim != config.obsDim)
        mismatch("obsDim", std::to_string(obsDim), std::to_string(config.obsDim));
    const auto actDim = r.get<std::int32_t>("actDim");
    if (actDim != config.actDim)
        mismatch("actDim", std::to_string(actDim), std::to_string(config.actDim));
    const auto hidden = r.getArray<int>("hidden sizes");
    if (hidden != config.hidden)
        mismatch("hidden layer sizes", joinSizes(hidden), joinSizes(config.hidden));
    const auto activation = r.get<std::uint8_t>("activation");
    if (activation != std::uint8_t(config.activation))
        mismatch("activation", activation ? "ReLU" : "tanh",
                 config.activation == Activation::ReLU ? "ReLU" : "tanh");
    const auto variant = r.get<std::uint8_t>("variant");
    if (variant != std::uint8_t(config.variant))
        mismatch("variant", variant ? "ValueNetwork" : "TwinQ",
                 config.variant == SacVariant::ValueNetwork ? "ValueNetwork" : "TwinQ");
    const auto norm = r.get<std::uint8_t>("normalizeObservations");
    if ((norm != 0) != config.normalizeObservations)
        mismatch("observation normalisation", norm ? "on" : "off",
                 config.normalizeObservations ? "on" : "off");
    // The networks learned on scaled inputs; fed with another scale they
    // would act on nonsense without any error, so the scale must match.
    const std::vector<float> scale =
        version >= 2 ? r.getArray<float>("observation scale") : std::vector<float>{};
    if (scale != config.obsScale) {
        auto describe = [](const std::vector<float>& v) {
            if (v.empty())
                return std::string("none");
            std::string s;
            for (std::size_t i = 0; i < v.size(); ++i) {
                if (i > 0)
                    s += ',';
                char buf[32];
                std::snprintf(buf, sizeof buf, "%g", double(v[i]));
                s += buf;
            }
            return s;
        };
        mismatch("observation scale", describe(scale) + (version < 2 ? " (version 1 file)" : ""),
                 describe(config.obsScale));
    }
    // The critics' layer normalisation adds parameters (version 3; earlier
    // files have none).
    const bool layerNorm = version >= 3 && r.get<std::uint8_t>("critic layer normalisation") != 0;
    if (layerNorm != config.criticLayerNorm)
        mismatch(
            "critic layer normalisation",
            std::string(layerNorm ? "on" : "off") +
                (version < 3 ? " (version " + std::to_string(version) + " file)" : std::string()),
            config.criticLayerNorm ? "on" : "off");
    // The critic ensemble (version 4; earlier files have the twin critics).
    const std::int32_t ensemble = version >= 4 ? r.get<std::int32_t>("critic ensemble size") : 2;
    if (ensemble != config.criticEnsemble)
        mismatch(
            "critic ensemble of",
            std::to_string(ensemble) + " critics" +
                (version < 4 ? " (version " + std::to_string(version) + " file)" : std::string()),
            std::to_string(config.criticEnsemble) + " critics");
    // The test actor's average (version 5; earlier files have none).
    const bool averaged = version >= 5 && r.get<std::uint8_t>("test actor average") != 0;
    if (averaged != testActor.has_value())
        mismatch(
            "a test actor average",
            std::string(averaged ? "on" : "off") +
                (version < 5 ? " (version " + std::to_string(version) + " file)" : std::string()),
            testActor ? "on" : "off");
    const auto capacity = r.get<std::uint64_t>("replay capacity");
    if (capacity != config.replayCapacity)
        mismatch("replay capacity", std::to_string(capacity),
                 std::to_string(config.replayCapacity));
}

void SacAgent::Impl::deserialize(detail::ByteReader& r, const std::string& path,
                                 std::uint32_t version) {
    checkShapes(r, version);

    updates = r.get<std::uint64_t>("update count");
    Rng::State s;
    for (auto& x : s)
        x = r.get<std::uint64_t>("RNG state");
    rng.setState(s);
    forEachNetwork([&](const char* name, Mlp<float>& net, Adam<float>* opt) {
        const std::size_t n = std::size_t(net.paramCount());
        const auto params = r.getArray<float>(name, n);
        std::copy(params.begin(), params.end(), net.params().data());
        if (opt) {
            opt->setSteps(r.get<std::uint64_t>(name));
            const auto m = r.getArray<float>(name, n);
            const auto v = r.getArray<float>(name, n);
            std::copy(m.begin(), m.end(), opt->firstMoment().data());
            std::copy(v.begin(), v.end(), opt->secondMoment().data());
        }
    });
    if (testActor) {
        const auto avg =
            r.getArray<float>("test actor average", std::size_t(testActor->paramCount()));
        std::copy(avg.begin(), avg.end(), testActor->params().data());
    }
    core.setLogAlpha(r.get<float>("log alpha"));
    Adam<float>& a = core.alphaOptimizer();
    a.setSteps(r.get<std::uint64_t>("alpha optimiser"));
    a.firstMoment()(0) = r.get<float>("alpha optimiser");
    a.secondMoment()(0) = r.get<float>("alpha optimiser");
    rewardSeen = r.get<std::uint8_t>("first-reward flag") != 0;
    rewardLearned =
        version >= 6 ? r.get<std::uint8_t>("first-reward-learned flag") != 0 : rewardSeen;
    const auto count = r.get<std::uint64_t>("normaliser");
    auto mean = r.getArray<double>("normaliser", std::size_t(config.obsDim));
    auto m2 = r.getArray<double>("normaliser", std::size_t(config.obsDim));
    normalizer.restore(count, std::move(mean), std::move(m2));
    refreshNormView();
    const auto size = r.get<std::uint64_t>("replay buffer");
    const auto next = r.get<std::uint64_t>("replay buffer");
    const std::size_t od = std::size_t(config.obsDim), ad = std::size_t(config.actDim);
    if (size > config.replayCapacity)
        r.fail("replay buffer holds " + std::to_string(size) +
               " transitions, more than its capacity");
    auto obs = r.getArray<float>("replay buffer observations", size * od);
    auto act = r.getArray<float>("replay buffer actions", size * ad);
    auto rew = r.getArray<float>("replay buffer rewards", size);
    auto nobs = r.getArray<float>("replay buffer next observations", size * od);
    auto done = r.getArray<std::uint8_t>("replay buffer done flags", size);
    try {
        replay.restore(size, next, std::move(obs), std::move(act), std::move(rew), std::move(nobs),
                       std::move(done));
    } catch (const std::invalid_argument& e) {
        r.fail(e.what());
    }
    if (!r.atEnd())
        r.fail("unexpected bytes after the replay buffer");
    (void)path;
}

void SacAgent::saveCheckpoint(const std::string& path) const {
    const std::string payload = m_impl->serialize();
    detail::ByteWriter w;
    for (char c : kMagic)
        w.put(c);
    w.put<std::uint32_t>(kCheckpointVersion);
    w.put<std::uint64_t>(payload.size());
    w.put<std::uint64_t>(detail::fnv1a64(payload.data(), payload.size()));
    w.bytes() += payload;
    detail::writeFileAtomically(path, w.bytes());
}

void SacAgent::loadCheckpoint(const std::string& path) {
    const std::string file = detail::readFile(path);
    const std::string where = "checkpoint " + path;
    if (file.size() < sizeof(kMagic) || std::memcmp(file.data(), kMagic, sizeof(kMagic)) != 0) {
        if (file.size() < sizeof(kMagic) && !file.empty() &&
            std::memcmp(file.data(), kMagic, file.size()) == 0)
            throw CheckpointError(where + ": truncated (" + std::to_string(file.size()) +
                                  " bytes, shorter than the header)");
        throw CheckpointError(where + ": not a cotilt agent checkpoint (no COTILTSC signature)");
    }
    detail::ByteReader header(file.data(), file.size(), where);
    for (std::size_t i = 0; i < sizeof(kMagic); ++i)
        header.get<char>("header");
    const auto version = header.get<std::uint32_t>("header");
    if (version < 1 || version > kCheckpointVersion)
        throw CheckpointError(where + ": file format version " + std::to_string(version) +
                              ", this build reads versions 1 to " +
                              std::to_string(kCheckpointVersion));
    const auto length = header.get<std::uint64_t>("header");
    const auto checksum = header.get<std::uint64_t>("header");
    const std::size_t have = file.size() - kHeaderBytes;
    if (have < length)
        throw CheckpointError(where + ": truncated (" + std::to_string(have) + " of " +
                              std::to_string(length) + " payload bytes)");
    if (have > length)
        throw CheckpointError(where + ": " + std::to_string(have - length) +
                              " unexpected bytes after the payload");
    const char* payload = file.data() + kHeaderBytes;
    if (detail::fnv1a64(payload, length) != checksum)
        throw CheckpointError(where + ": corrupt (checksum mismatch)");

    // Into a fresh agent; this one is replaced only if everything loads.
    auto fresh = std::make_unique<Impl>(m_impl->config);
    detail::ByteReader r(payload, length, where);
    fresh->deserialize(r, path, version);
    m_impl = std::move(fresh);
}

} // namespace cotilt::agent
