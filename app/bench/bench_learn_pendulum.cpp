// cotilt-bench learn-pendulum: trains the SAC learner on Pendulum (Gym's
// Pendulum-v1) for a number of environment steps, one update per step after a
// random warm-up, then prints the mean return of deterministic evaluation
// episodes. Common SAC implementations reach about −150 to −200 at 20,000 steps.

#include "bench_options.h"
#include "bench_session.h"

#include "cotilt/agent/pendulum.h"
#include "cotilt/agent/sac_agent.h"

#include <chrono>
#include <cstdio>

namespace cotilt::bench {

namespace {

using cotilt::agent::Pendulum;
using cotilt::agent::SacAgent;
using cotilt::agent::SacConfig;

double evaluate(SacAgent& agent, std::uint64_t seed, int episodes) {
    Pendulum env(seed);
    double total = 0;
    float obs[Pendulum::kObsDim], action[Pendulum::kActDim];
    for (int e = 0; e < episodes; ++e) {
        env.reset(obs);
        while (!env.episodeOver()) {
            agent.act(obs, action, true);
            total += env.step(action, obs);
        }
    }
    return total / episodes;
}

} // namespace

int benchLearnPendulum(const Args& args) {
    try {
        const BenchOptions o(args, {{"steps", "20000"},
                                    {"seed", "1"},
                                    {"preset", "paper"},
                                    {"warmup", "1000"},
                                    {"eval-episodes", "10"},
                                    {"eval-every", "0"},
                                    {"threads", "1"},
                                    {"variant", "twinq"}});
        const long long steps = o.integer("steps");
        const long long warmup = o.integer("warmup");
        const long long evalEvery = o.integer("eval-every");
        const int evalEpisodes = int(o.integer("eval-episodes"));
        const auto seed = std::uint64_t(o.integer("seed"));
        if (steps <= 0 || warmup < 0 || evalEpisodes <= 0 || evalEvery < 0)
            throw std::invalid_argument("--steps and --eval-episodes must be > 0, --warmup and "
                                        "--eval-every >= 0");

        SacConfig config = SacConfig::preset(o.str("preset"));
        config.obsDim = Pendulum::kObsDim;
        config.obsScale.clear(); // the paper preset's scale is the tray state's
        config.actDim = Pendulum::kActDim;
        withoutRandomPhase(config); // Pendulum's rewards are never positive
        config.alphaMin = 0;
        config.alphaLr = config.lr;
        config.seed = seed;
        config.threads = int(o.integer("threads"));
        const std::string variant = o.str("variant");
        if (variant == "value")
            config.variant = agent::SacVariant::ValueNetwork;
        else if (variant != "twinq")
            throw std::invalid_argument("option '--variant' must be twinq or value, got '" +
                                        variant + "'");
        SacAgent agent(config);

        Pendulum env(seed * 7919 + 17);
        agent::Rng warmupRng(seed ^ 0x5eed);
        float obs[Pendulum::kObsDim], next[Pendulum::kObsDim], action[Pendulum::kActDim];
        env.reset(obs);
        const auto t0 = std::chrono::steady_clock::now();
        double updateSeconds = 0;
        for (long long t = 0; t < steps; ++t) {
            if (t < warmup)
                agent::randomAction(warmupRng, action, Pendulum::kActDim);
            else
                agent.act(obs, action, false);
            const float reward = env.step(action, next);
            // The 200-step limit is a time limit, not a terminal state.
            agent.addTransition(obs, action, reward, next, false);
            std::copy(next, next + Pendulum::kObsDim, obs);
            if (env.episodeOver())
                env.reset(obs);
            if (t + 1 >= warmup) {
                const auto u0 = std::chrono::steady_clock::now();
                agent.update();
                updateSeconds +=
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - u0).count();
            }
            if (evalEvery > 0 && (t + 1) % evalEvery == 0 && t + 1 < steps)
                std::printf("{\"bench\":\"learn-pendulum\",\"preset\":\"%s\",\"seed\":%llu,"
                            "\"steps\":%lld,\"eval_return\":%.1f,\"alpha\":%.4f}\n",
                            o.str("preset").c_str(), (unsigned long long)seed, t + 1,
                            evaluate(agent, seed + 1000003, evalEpisodes), agent.alpha());
        }
        const double eval = evaluate(agent, seed + 1000003, evalEpisodes);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("{\"bench\":\"learn-pendulum\",\"preset\":\"%s\",\"variant\":\"%s\","
                    "\"seed\":%llu,\"steps\":%lld,"
                    "\"eval_episodes\":%d,\"eval_return\":%.1f,\"updates\":%llu,\"alpha\":%.4f,"
                    "\"seconds\":%.2f,\"update_seconds\":%.2f}\n",
                    o.str("preset").c_str(), variant.c_str(), (unsigned long long)seed, steps,
                    evalEpisodes, eval, (unsigned long long)agent.updateCount(), agent.alpha(),
                    seconds, updateSeconds);
        return 0;
    } catch (const BenchOptions::HelpRequested&) {
        std::printf("usage: cotilt-bench learn-pendulum [--steps 20000] [--seed 1] [--preset P]\n"
                    "       [--warmup 1000] [--eval-episodes 10] [--eval-every 0] [--threads 1]\n"
                    "       [--variant twinq|value]\n"
                    "  P: %s (default paper)\n"
                    "Trains SAC on Pendulum (one update per step after --warmup random steps)\n"
                    "and prints the mean return of deterministic evaluation episodes.\n",
                    agent::SacConfig::presetNamesText().c_str());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-bench learn-pendulum: %s\n", e.what());
        return 2;
    }
}

} // namespace cotilt::bench
