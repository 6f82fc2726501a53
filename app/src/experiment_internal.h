#pragma once
// Shared by the experiment engine's sources (experiment_controller.cpp: the
// threads and the stage dispatch; experiment_prepare.cpp: a new session and a
// resume, with its checks; experiment_stages.cpp: the session's plan).

#include "cotilt/app/experiment_controller.h"

#include <QJsonDocument>
#include <QJsonObject>

namespace cotilt::app {

namespace detail {

// splitmix64 over the seed and a tag: the seeds of the session's parts.
inline quint64 mixSeed(quint64 seed, quint64 a, quint64 b = 0) {
    quint64 z = seed * 0x9E3779B97F4A7C15ull + a * 0xBF58476D1CE4E5B9ull +
                b * 0x94D049BB133111EBull + 0x2545F4914F6CDD1Dull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return z == 0 ? 1 : z;
}

enum SeedTag : quint64 {
    kTagAgent = 1,
    kTagPerson = 2,
    kTagExpert = 3,
    kTagTray = 4,
    kTagActions = 5,
    kTagProbe = 6
};

inline int phaseNumber(Phase p) {
    return static_cast<int>(p);
}

inline QJsonObject parseObject(const QString& json) {
    return QJsonDocument::fromJson(json.toUtf8()).object();
}

} // namespace detail

struct ExperimentController::Stage {
    enum Kind { Segment, Burst, ConcurrentTrain, Checkpoint } kind = Segment;
    int block = 0;
    Phase phase = Phase::Train;
    AgentMode mode = AgentMode::Random;
    int episodes = 0;
    int steps = 0;
    qint64 updates = 0;
    double updatesPerStep = 0.0;
};

} // namespace cotilt::app
