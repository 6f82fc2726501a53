#pragma once
// Shared by test_twin_session and test_twin_resume: a tiny two-block protocol, a study database
// with one subject, and a rig SessionSetup pointing at an in-process twin.

#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/study_database.h"
#include "test_twin_support.h"

#include <QTemporaryDir>

#include <functional>

namespace cotilt::testing {

using namespace cotilt::app;

// Block 0's tests, then one block of training (`trainSteps`), `updates`
// offline updates and `tests1` tests; episodes of `cap` steps.
inline Protocol tinyProtocol(int tests0, int trainSteps, int updates, int tests1, int cap) {
    const QByteArray json = QStringLiteral(R"({"name": "rig-session-test", "schedule": "offline",
            "episodeStepCap": %1,
            "blocks": [{"interactionSteps": 0, "offlineUpdates": 0, "testTrials": %2,
                        "probeTrials": 0, "randomAgent": true},
                       {"interactionSteps": %3, "offlineUpdates": %4, "testTrials": %5,
                        "probeTrials": 0, "randomAgent": true}],
            "humanHumanTrials": 0, "probePartner": "intermediate"})")
                                .arg(cap)
                                .arg(tests0)
                                .arg(trainSteps)
                                .arg(updates)
                                .arg(tests1)
                                .toUtf8();
    return parseProtocol(json, "rig-session-test");
}

struct Study {
    QTemporaryDir dir;
    QString path;
    qint64 subject = 0;
    Study() {
        path = dir.filePath("study.sqlite");
        StudyDatabase db(path);
        SubjectRecord r;
        r.code = "S01";
        subject = db.addSubject(r).id;
    }
};

inline std::unique_ptr<InProcessTwin> makeTwin() {
    twin::TwinSettings s;
    s.layout = paperLayout();
    s.partner = "none";
    s.markerNoiseM = 0.0005;
    return std::make_unique<InProcessTwin>(s);
}

inline SessionSetup rigSetup(const InProcessTwin& twin, const Protocol& protocol,
                             std::shared_ptr<Partner> person) {
    SessionSetup setup;
    setup.protocol = protocol;
    setup.layout = paperLayout();
    setup.seed = 7;
    setup.person = std::move(person);
    setup.backend = Backend::Rig;
    const auto rig = twin.rigSettings(false);
    setup.environmentFactory = robot::rigEnvironmentFactory(rig);
    setup.backendConfig = robot::rigDescription(rig, {});
    return setup;
}

} // namespace cotilt::testing
