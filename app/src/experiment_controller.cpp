#include "cotilt/app/experiment_controller.h"

#include "cotilt/agent/sac_agent.h"
#include "cotilt/app/keyboard_partner.h"
#include "cotilt/app/learner_worker.h"
#include "cotilt/app/mocap_hand_partner.h"
#include "cotilt/app/random_partner.h"
#include "cotilt/app/recorder.h"
#include "cotilt/app/sac_spec.h"
#include "cotilt/app/study_database.h"
#include "cotilt/sim/tray_world.h"

#include <QCryptographicHash>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QSaveFile>
#include <QThread>

#include <algorithm>
#include <cmath>
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif
#include <exception>

namespace cotilt::app {

namespace {

// splitmix64 over the seed and a tag: the seeds of the session's parts.
quint64 mixSeed(quint64 seed, quint64 a, quint64 b = 0) {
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

int phaseNumber(Phase p) {
    return static_cast<int>(p);
}

QJsonObject parseObject(const QString& json) {
    return QJsonDocument::fromJson(json.toUtf8()).object();
}

} // namespace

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

ExperimentController::ExperimentController(QString databasePath, QObject* parent)
    : QObject(parent)
    , m_dbPath(std::move(databasePath)) {
    registerRecordMetaTypes();
    qRegisterMetaType<SessionProgress>();
    qRegisterMetaType<SessionOutcome>();
    qRegisterMetaType<SegmentPlan>();
    qRegisterMetaType<SegmentResult>();
    qRegisterMetaType<TraySnapshot>();
    qRegisterMetaType<LoopTimingReport>();
    qRegisterMetaType<std::vector<LearningCurvePoint>>();
}

ExperimentController::~ExperimentController() {
    if (m_threaded && m_running) {
        m_stopRequested = true;
        if (m_loop)
            m_loop->requestAbort();
        if (m_learner)
            m_learner->requestAbort();
    }
    for (QThread* t : {m_loopThread, m_learnerThread}) {
        if (t) {
            t->quit();
            t->wait();
        }
    }
    if (m_recorderThread) {
        if (m_recorder)
            QMetaObject::invokeMethod(m_recorder, "flushAndStop", Qt::BlockingQueuedConnection);
        m_recorderThread->quit();
        m_recorderThread->wait();
    }
    if (!m_threaded) {
        if (m_recorder)
            m_recorder->flushAndStop();
        delete m_loop;
        delete m_learner;
        delete m_recorder;
    }
}

QString ExperimentController::checkpointPath(int block) const {
    return QDir(m_checkpointDir)
        .filePath(QStringLiteral("attempt-%1-block-%2.ckpt").arg(m_attempt).arg(block));
}

void ExperimentController::buildObjects(const SessionSetup& setup, const SessionRecord& session) {
    m_setup = setup;
    m_session = session;
    m_sessionId = session.id;
    m_attempt = session.attempt;
    const quint64 seed = session.seed;

    agent::SacConfig sac;
    if (setup.sacConfig) {
        sac = *setup.sacConfig;
    } else {
        try {
            sac = sacConfigFromPresetSpec(setup.preset);
        } catch (const std::exception& e) {
            throw SessionError(QStringLiteral("--preset '%1': %2 (known: paper, sb3)")
                                   .arg(setup.preset, e.what())
                                   .toStdString());
        }
    }
    sac.seed = mixSeed(seed, kTagAgent);

    if (setup.person) {
        m_person = setup.person;
    } else if (setup.partnerSpec == "random") {
        m_person = std::make_shared<RandomPartner>(TrayAxis::Y, mixSeed(seed, kTagPerson));
    } else if (setup.partnerSpec == "keyboard") {
        m_person = std::make_shared<KeyboardPartner>(TrayAxis::Y);
    } else if (setup.partnerSpec == "mocap" && setup.environmentFactory) {
        m_person = std::make_shared<MocapHandPartner>();
    } else {
        QString why;
        const auto profile = PersonProfile::parse(setup.partnerSpec, &why);
        if (!profile)
            throw SessionError(QStringLiteral("--partner: %1").arg(why).toStdString());
        m_person = std::make_shared<SimulatedPerson>(*profile, setup.layout, TrayAxis::Y,
                                                     mixSeed(seed, kTagPerson));
    }
    m_expert = std::make_shared<ExpertPartner>(setup.layout, mixSeed(seed, kTagExpert));

    m_slot = std::make_shared<PolicySlot>();
    LearnerConfig lc;
    lc.sessionId = m_sessionId;
    lc.attempt = m_attempt;
    try {
        m_learner = new LearnerWorker(sac, m_slot, lc);
    } catch (const std::exception& e) {
        throw SessionError(QStringLiteral("agent settings: %1").arg(e.what()).toStdString());
    }

    ControlLoopConfig cc;
    cc.sessionId = m_sessionId;
    cc.attempt = m_attempt;
    cc.realTime = !setup.environmentFactory && (setup.realTime || m_person->isPerson());
    cc.environmentKeepsTime = static_cast<bool>(setup.environmentFactory);
    cc.tiltStart = setup.tiltStart;
    cc.startTiltsRad = setup.layout.startTiltsRad;
    m_loop = new ControlLoop(nullptr, m_slot, cc);
    const sim::Layout layout = setup.layout;
    m_loop->setEnvironmentFactory([layout](quint64 s) -> std::unique_ptr<sim::Environment> {
        return std::make_unique<sim::TrayWorld>(layout, s);
    });
    if (setup.environmentFactory)
        m_loop->setEnvironmentFactory(setup.environmentFactory);
    m_recorder = new Recorder(m_dbPath);
    m_recorder->setCommitIntervalMs(m_commitIntervalMs);
}

qint64 ExperimentController::prepareSession(qint64 subjectId, const SessionSetup& setup) {
    if (m_prepared)
        throw SessionError("this controller has already prepared a session; make a new one");
    if (setup.protocol.blocks.empty())
        throw SessionError("the protocol has no blocks");
    if (!m_db)
        m_db = std::make_unique<StudyDatabase>(m_dbPath);
    if (!m_db->subject(subjectId))
        throw SessionError(QStringLiteral("no subject with id %1 in %2")
                               .arg(subjectId)
                               .arg(m_dbPath)
                               .toStdString());

    // Check everything that can be wrong before the session row exists.
    // The row's backend decides how the session may be resumed: it must say the truth.
    if (setup.environmentFactory && setup.backend == QLatin1String("sim"))
        throw SessionError("an environment factory (the rig) was given for a session whose "
                           "backend is 'sim': set SessionSetup::backend to \"rig\"");
    if (!setup.environmentFactory && setup.backend == QLatin1String("rig"))
        throw SessionError("a 'rig' session needs the rig's environment factory "
                           "(robot::rigEnvironmentFactory)");
    if (setup.partnerSpec == "mocap" && !setup.person && !setup.environmentFactory)
        throw SessionError("--partner mocap: the hand tray needs the rig (--backend rig)");
    if (!setup.person && setup.partnerSpec != "random" && setup.partnerSpec != "keyboard" &&
        setup.partnerSpec != "mocap") {
        QString why;
        if (!PersonProfile::parse(setup.partnerSpec, &why))
            throw SessionError(QStringLiteral("--partner: %1").arg(why).toStdString());
    }
    if (!setup.sacConfig) {
        try {
            (void)sacConfigFromPresetSpec(setup.preset);
        } catch (const std::exception& e) {
            throw SessionError(
                QStringLiteral("--preset '%1': %2").arg(setup.preset, e.what()).toStdString());
        }
    }
    try {
        sim::validateLayout(setup.layout, setup.layout.name);
    } catch (const std::exception& e) {
        throw SessionError(QStringLiteral("layout: %1").arg(e.what()).toStdString());
    }

    SessionRecord s;
    s.subjectId = subjectId;
    s.protocolJson = QString::fromUtf8(setup.protocol.toJson());
    s.layoutJson = QString::fromStdString(sim::layoutToJson(setup.layout));
    s.partner = setup.person ? setup.person->name() : setup.partnerSpec;
    s.backend = setup.backend;
    s.preset = setup.sacConfig ? QStringLiteral("custom") : setup.preset;
    s.seed = setup.seed;
    s.started = QDateTime::currentDateTimeUtc();
    s.status = SessionStatus::Created;
    s.lastCompletedBlock = -1;
    s.attempt = 0;
    s = m_db->createSession(s);

    m_checkpointDir = setup.checkpointDir.isEmpty()
                          ? QStringLiteral("%1.checkpoints/session-%2").arg(m_dbPath).arg(s.id)
                          : setup.checkpointDir;
    if (!QDir().mkpath(m_checkpointDir))
        throw SessionError(QStringLiteral("cannot create the checkpoint folder %1")
                               .arg(m_checkpointDir)
                               .toStdString());

    buildObjects(setup, s);
    if (!setup.backendConfig.isEmpty()) {
        EventRecord e;
        e.sessionId = s.id;
        e.attempt = s.attempt;
        e.type = QStringLiteral("backend-config");
        e.detail = setup.backendConfig;
        m_startEvents.push_back(e);
    }
    buildStages(0);
    m_prepared = true;
    return s.id;
}

QJsonObject ExperimentController::recordedBackendConfig(const StudyDatabase& db, qint64 sessionId) {
    QJsonObject found;
    for (const EventRecord& e : db.events(sessionId)) {
        if (e.type == QLatin1String("backend-config")) {
            // By time: the newest description wins ("unchecked" notes of a
            // resume that had none are not one).
            const QJsonObject o = parseObject(e.detail);
            if (o.contains(QLatin1String("calibrationSha256")))
                found = o;
        }
    }
    return found;
}

// An event of the controller's own (not the loop's): to the recorder in its
// thread, and to the GUI.
void ExperimentController::recordOwnEvent(const EventRecord& e) {
    if (m_threaded)
        QMetaObject::invokeMethod(
            m_recorder, [r = m_recorder, e] { r->recordEvent(e); }, Qt::QueuedConnection);
    else
        m_recorder->recordEvent(e);
    emit eventOccurred(e);
}

void ExperimentController::recordStartEvents() {
    const QDateTime now = QDateTime::currentDateTimeUtc();
    for (EventRecord e : m_startEvents) {
        e.time = now;
        recordOwnEvent(e);
    }
    m_startEvents.clear();
}

qint64 ExperimentController::prepareResume(qint64 sessionId, std::shared_ptr<Partner> person,
                                           ControlLoop::EnvironmentFactory environmentFactory) {
    if (m_prepared)
        throw SessionError("this controller has already prepared a session; make a new one");
    if (!m_db)
        m_db = std::make_unique<StudyDatabase>(m_dbPath);
    const auto rec = m_db->session(sessionId);
    if (!rec)
        throw SessionError(
            QStringLiteral("no session %1 in %2").arg(sessionId).arg(m_dbPath).toStdString());
    if (rec->status == SessionStatus::Completed)
        throw SessionError(QStringLiteral("session %1 in %2 is already completed")
                               .arg(sessionId)
                               .arg(m_dbPath)
                               .toStdString());

    SessionSetup setup;
    try {
        setup.protocol = parseProtocol(rec->protocolJson.toUtf8(),
                                       QStringLiteral("session %1's protocol").arg(sessionId));
        setup.layout = sim::parseLayout(rec->layoutJson.toStdString(), "session layout");
    } catch (const std::exception& e) {
        throw SessionError(QStringLiteral("session %1 cannot be resumed: %2")
                               .arg(sessionId)
                               .arg(e.what())
                               .toStdString());
    }
    setup.partnerSpec = rec->partner;
    setup.person = std::move(person);
    setup.preset = rec->preset;
    setup.seed = rec->seed;
    setup.backend = rec->backend;
    // The world the session ran in, and only that one.
    if (setup.backend == QLatin1String("rig")) {
        if (!environmentFactory)
            throw SessionError(
                QStringLiteral(
                    "session %1 ran on the rig: resume it with the rig's links, e.g. cotilt-run "
                    "--resume --backend rig --robot HOST --mocap HOST [--calibration FILE] (the "
                    "GUI: choose the rig backend and its settings)")
                    .arg(sessionId)
                    .toStdString());
        setup.environmentFactory = std::move(environmentFactory);
    } else if (setup.backend == QLatin1String("sim")) {
        if (environmentFactory)
            throw SessionError(
                QStringLiteral("session %1 ran on the simulated tray (backend 'sim'): it cannot "
                               "continue on the rig; resume it without the rig (no --backend rig)")
                    .arg(sessionId)
                    .toStdString());
    } else {
        throw SessionError(QStringLiteral("session %1 ran on the unknown backend '%2'; this "
                                          "build resumes 'sim' and 'rig' sessions")
                               .arg(sessionId)
                               .arg(setup.backend)
                               .toStdString());
    }
    QVector<EventRecord> startEvents;
    if (setup.backend == QLatin1String("rig")) {
        const QJsonObject before = recordedBackendConfig(*m_db, sessionId);
        const QJsonObject now = parseObject(m_resumeBackendConfig);
        const QString hashBefore = before.value("calibrationSha256").toString();
        const QString hashNow = now.value("calibrationSha256").toString();
        auto event = [&](const QString& type, const QString& detail) {
            EventRecord e;
            e.sessionId = sessionId;
            e.type = type;
            e.detail = detail;
            startEvents.push_back(e);
        };
        if (now.isEmpty()) {
            QJsonObject o;
            o["unchecked"] = QStringLiteral(
                "resumed without a description of the rig: its calibration was not checked");
            event(QStringLiteral("backend-config"),
                  QString::fromUtf8(QJsonDocument(o).toJson(QJsonDocument::Compact)));
        } else {
            if (!before.isEmpty() && hashBefore != hashNow) {
                const QString what =
                    QStringLiteral("session %1 ran with the calibration %2 (sha256 %3); the rig "
                                   "now has %4 (sha256 %5)")
                        .arg(sessionId)
                        .arg(before.value("calibration").toString(QStringLiteral("(defaults)")),
                             hashBefore,
                             now.value("calibration").toString(QStringLiteral("(defaults)")),
                             hashNow);
                if (!m_acceptCalibrationChange)
                    throw SessionError(
                        (what +
                         QStringLiteral(": the tray frame, and so every recorded tilt and ball "
                                        "position, would change mid-session. Resume with the "
                                        "session's calibration file, or accept the change "
                                        "explicitly (cotilt-run --accept-calibration-change; it is "
                                        "recorded)"))
                            .toStdString());
                event(QStringLiteral("calibration-changed"), what + QStringLiteral(" (accepted)"));
            }
            event(QStringLiteral("backend-config"), m_resumeBackendConfig);
        }
    }

    const int last = rec->lastCompletedBlock;
    QString checkpointFile;
    QJsonObject engineState;
    if (last >= 0) {
        // Every file the resume reads is checked against the database before
        // anything is written, so a refused resume leaves the session as it was.
        engineState = checkedEngineState(*m_db, sessionId, last, &checkpointFile);
        m_checkpointDir = QFileInfo(checkpointFile).absolutePath();
    } else {
        m_checkpointDir = QStringLiteral("%1.checkpoints/session-%2").arg(m_dbPath).arg(sessionId);
    }
    QDir().mkpath(m_checkpointDir);

    // The objects of the next attempt, with the checkpoint loaded, before the
    // database is told: a checkpoint that does not load leaves the session,
    // and its attempt, as they were.
    SessionRecord next = *rec;
    next.attempt = rec->attempt + 1;
    buildObjects(setup, next);
    if (!checkpointFile.isEmpty()) {
        QString failure;
        auto c = connect(m_learner, &LearnerWorker::failed, this,
                         [&failure](const QString& m) { failure = m; });
        m_learner->loadCheckpoint(checkpointFile);
        disconnect(c);
        if (!failure.isEmpty())
            throw SessionError(
                QStringLiteral("session %1: %2").arg(sessionId).arg(failure).toStdString());
        applyEngineState(engineState, checkpointFile + QStringLiteral(".engine.json"));
    }
    const SessionRecord resumed = m_db->beginResume(sessionId);
    if (resumed.attempt != next.attempt)
        throw SessionError(QStringLiteral("session %1 was resumed by another program meanwhile "
                                          "(attempt %2, expected %3)")
                               .arg(sessionId)
                               .arg(resumed.attempt)
                               .arg(next.attempt)
                               .toStdString());
    m_session = resumed;
    for (EventRecord& e : startEvents) {
        e.attempt = resumed.attempt;
        m_startEvents.push_back(e);
    }
    m_curve =
        cotilt::app::learningCurve(m_db->scoresByBlock(sessionId, Phase::Test), setup.protocol);
    buildStages(last + 1);
    m_prepared = true;
    return sessionId;
}

namespace {

// The sha256 (lower-case hex) and size of a file; empty when it cannot be read.
QString fileSha256(const QString& path, qint64* size = nullptr) {
    QFile file(path);
    QCryptographicHash hash(QCryptographicHash::Sha256);
    if (!file.open(QIODevice::ReadOnly) || !hash.addData(&file))
        return {};
    if (size)
        *size = file.size();
    return QString::fromLatin1(hash.result().toHex());
}

} // namespace

void ExperimentController::writeEngineState(int block, const QString& checkpointSha256) {
    QJsonObject o;
    o["block"] = block;
    o["personTrials"] = m_person->trialsCompleted();
    o["updates"] = static_cast<qint64>(m_updatesDone);
    // The partners' random streams as they are at the block's end: a resume
    // continues them, so the next block draws what it would have drawn.
    o["personRng"] = m_person->randomState();
    o["expertRng"] = m_expert->randomState();
    o["checkpointSha256"] = checkpointSha256;
    QSaveFile f(checkpointPath(block) + ".engine.json");
    if (!f.open(QIODevice::WriteOnly) || f.write(QJsonDocument(o).toJson()) < 0 || !f.commit())
        m_failure = QStringLiteral("cannot write %1: %2").arg(f.fileName(), f.errorString());
}

QJsonObject ExperimentController::checkedEngineState(const StudyDatabase& db, qint64 sessionId,
                                                     int block, QString* checkpointFile) {
    auto refuse = [&](const QString& what) {
        return SessionError(QStringLiteral("session %1 cannot be resumed from block %2: %3")
                                .arg(sessionId)
                                .arg(block)
                                .arg(what)
                                .toStdString());
    };
    const auto ck = db.checkpointForBlock(sessionId, block);
    if (!ck)
        throw refuse(QStringLiteral("no checkpoint recorded for its last completed block"));
    if (!QFileInfo::exists(ck->path))
        throw refuse(QStringLiteral("the checkpoint %1 is missing").arg(ck->path));
    qint64 size = -1;
    const QString sha = fileSha256(ck->path, &size);
    if (sha.isEmpty())
        throw refuse(QStringLiteral("the checkpoint %1 cannot be read").arg(ck->path));
    if (ck->sha256.isEmpty())
        throw refuse(QStringLiteral("the database holds no sha256 of the checkpoint %1, so it "
                                    "cannot be checked")
                         .arg(ck->path));
    if (sha != ck->sha256)
        throw refuse(QStringLiteral("the checkpoint %1 is not the one the database recorded "
                                    "(sha256 %2, %3 bytes recorded; the file has sha256 %4, %5 "
                                    "bytes): it was replaced or damaged")
                         .arg(ck->path, ck->sha256)
                         .arg(ck->sizeBytes)
                         .arg(sha)
                         .arg(size));
    const QString enginePath = ck->path + QStringLiteral(".engine.json");
    QFile f(enginePath);
    if (!f.open(QIODevice::ReadOnly))
        throw refuse(QStringLiteral("%1 is missing (the engine state beside the checkpoint)")
                         .arg(enginePath));
    QJsonParseError pe;
    const QJsonDocument doc = QJsonDocument::fromJson(f.readAll(), &pe);
    if (pe.error != QJsonParseError::NoError || !doc.isObject())
        throw refuse(QStringLiteral("%1 is not a JSON object (%2 at byte %3): cut short or "
                                    "damaged")
                         .arg(enginePath, pe.errorString())
                         .arg(pe.offset));
    const QJsonObject o = doc.object();
    if (!o.value("block").isDouble() || o.value("block").toInt(-1) != block)
        throw refuse(
            QStringLiteral("%1: 'block' is %2, not %3")
                .arg(enginePath, QString::fromUtf8(QJsonDocument(QJsonArray{o.value("block")})
                                                       .toJson(QJsonDocument::Compact)))
                .arg(block));
    const QJsonValue trials = o.value("personTrials");
    if (!trials.isDouble() || trials.toDouble() < 0 || trials.toDouble() > 1e9 ||
        trials.toDouble() != std::floor(trials.toDouble()))
        throw refuse(QStringLiteral("%1: 'personTrials' is missing or not a whole number >= 0")
                         .arg(enginePath));
    if (o.contains("checkpointSha256") && o.value("checkpointSha256").toString() != sha)
        throw refuse(QStringLiteral("%1 belongs to another checkpoint (sha256 %2, the checkpoint "
                                    "has %3)")
                         .arg(enginePath, o.value("checkpointSha256").toString(), sha));
    for (const char* key : {"personRng", "expertRng"})
        if (o.contains(QLatin1String(key)) && !o.value(QLatin1String(key)).isString())
            throw refuse(QStringLiteral("%1: '%2' is not a text").arg(enginePath, key));
    if (checkpointFile)
        *checkpointFile = ck->path;
    return o;
}

void ExperimentController::applyEngineState(const QJsonObject& o, const QString& enginePath) {
    m_person->setTrialsCompleted(o.value("personTrials").toInt());
    // A file of an older build has no streams: the partners then start theirs anew.
    auto restore = [&](Partner& p, const char* key) {
        if (!o.contains(QLatin1String(key)))
            return;
        if (!p.setRandomState(o.value(QLatin1String(key)).toString()))
            throw SessionError(QStringLiteral("session %1: %2: '%3' is not a random state of "
                                              "the %4 partner")
                                   .arg(m_sessionId)
                                   .arg(enginePath, key, p.name())
                                   .toStdString());
    };
    restore(*m_person, "personRng");
    restore(*m_expert, "expertRng");
}

void ExperimentController::buildStages(int fromBlock) {
    m_stages.clear();
    m_stage = 0;
    const Protocol& p = m_setup.protocol;
    const int n = static_cast<int>(p.blocks.size());
    for (int b = std::max(fromBlock, 0); b < n; ++b) {
        const ProtocolBlock& blk = p.blocks[static_cast<std::size_t>(b)];
        if (blk.interactionSteps > 0) {
            Stage s;
            s.block = b;
            s.phase = Phase::Train;
            s.mode = blk.randomAgent ? AgentMode::Random : AgentMode::Stochastic;
            s.steps = blk.interactionSteps;
            if (p.schedule == Schedule::Concurrent) {
                s.kind = Stage::ConcurrentTrain;
                s.updatesPerStep = p.updatesPerStep;
            }
            m_stages.push_back(s);
        }
        if (p.schedule == Schedule::Offline && blk.offlineUpdates > 0) {
            Stage s;
            s.kind = Stage::Burst;
            s.block = b;
            s.updates = blk.offlineUpdates;
            m_stages.push_back(s);
        }
        // Before any learning the agent has no policy: it acts at random.
        const AgentMode testMode = b == 0 ? AgentMode::Random : AgentMode::Mean;
        if (blk.testTrials > 0) {
            Stage s;
            s.block = b;
            s.phase = Phase::Test;
            s.mode = testMode;
            s.episodes = blk.testTrials;
            m_stages.push_back(s);
        }
        if (blk.probeTrials > 0) {
            Stage s;
            s.block = b;
            s.phase = Phase::Probe;
            s.mode = testMode;
            s.episodes = blk.probeTrials;
            m_stages.push_back(s);
        }
        Stage ck;
        ck.kind = Stage::Checkpoint;
        ck.block = b;
        m_stages.push_back(ck);
    }
    if (p.humanHumanTrials > 0 && n > 0) {
        // Numbered as a block after the last, so that a resume marks an
        // interrupted human–human phase like any unfinished block.
        Stage s;
        s.block = n;
        s.phase = Phase::HumanHuman;
        s.mode = AgentMode::Partner;
        s.episodes = p.humanHumanTrials;
        m_stages.push_back(s);
    }
}

SegmentPlan ExperimentController::planFor(const Stage& stage) {
    SegmentPlan plan;
    plan.block = stage.block;
    plan.phase = stage.phase;
    plan.agentMode = stage.mode;
    plan.episodes = stage.episodes;
    plan.stepBudget = stage.steps;
    plan.episodeStepCap = m_setup.protocol.episodeStepCap;
    plan.firstIndex = 0;
    plan.feedLearner = stage.phase == Phase::Train;
    const quint64 seed = m_session.seed;
    plan.rngSeed = mixSeed(seed, kTagActions,
                           static_cast<quint64>(stage.block * 8 + phaseNumber(stage.phase)));
    plan.environmentSeed =
        mixSeed(seed, kTagTray, static_cast<quint64>(stage.block * 8 + phaseNumber(stage.phase)));
    if (stage.phase == Phase::Probe) {
        // A fixed partner: the same profile, unpractised, the same noise each time.
        // parseProtocol refused a probe partner that is not one.
        QString why;
        PersonProfile probe =
            PersonProfile::parse(m_setup.protocol.probePartner, &why).value_or(PersonProfile{});
        plan.person = std::make_shared<SimulatedPerson>(probe, m_setup.layout, TrayAxis::Y,
                                                        mixSeed(seed, kTagProbe));
    } else {
        plan.person = m_person;
    }
    if (stage.mode == AgentMode::Partner)
        plan.agentAxisPartner = m_expert;
    return plan;
}

void ExperimentController::wire(bool threaded) {
    const Qt::ConnectionType q = threaded ? Qt::QueuedConnection : Qt::DirectConnection;
    connect(m_loop, &ControlLoop::episodeStarted, m_recorder, &Recorder::recordEpisodeStarted, q);
    connect(m_loop, &ControlLoop::transitionsReady, m_recorder, &Recorder::recordTransitions, q);
    connect(m_loop, &ControlLoop::episodeFinished, m_recorder, &Recorder::recordEpisodeFinished, q);
    connect(m_loop, &ControlLoop::eventOccurred, m_recorder, &Recorder::recordEvent, q);
    connect(m_loop, &ControlLoop::learningTransitions, m_learner, &LearnerWorker::addTransitions,
            q);
    connect(m_learner, &LearnerWorker::updatesReady, m_recorder, &Recorder::recordUpdates, q);

    connect(
        m_loop, &ControlLoop::episodeFinished, this,
        [this](const EpisodeRecord& e) { emit episodeFinished(e); }, q);
    connect(
        m_loop, &ControlLoop::eventOccurred, this,
        [this](const EventRecord& e) { emit eventOccurred(e); }, q);
    connect(
        m_loop, &ControlLoop::loopTiming, this,
        [this](const LoopTimingReport& r) { emit loopTiming(r); }, q);
    connect(
        m_loop, &ControlLoop::traySnapshot, this,
        [this](const TraySnapshot& s) {
            emit traySnapshot(s);
            emitProgress(phaseName(s.phase), s.block, s.phase, s.segmentStep, s.segmentSteps);
        },
        q);
    connect(
        m_learner, &LearnerWorker::updatesReady, this,
        [this](const QVector<UpdateRecord>& u) {
            if (!u.isEmpty())
                m_updatesDone = u.back().updateIndex;
            emit updateMetrics(u);
        },
        q);
    connect(
        m_learner, &LearnerWorker::burstProgress, this,
        [this](int block, qint64 done, qint64 total, double) {
            const double elapsed = m_stageTimer.nsecsElapsed() * 1e-9;
            if (done > 0)
                m_updateSeconds = elapsed / static_cast<double>(done);
            m_updatesLeft = std::max<qint64>(total - done, 0);
            emitProgress(QStringLiteral("updates"), block, Phase::Train, 0, 0);
        },
        q);
    connect(m_learner, &LearnerWorker::failed, this, &ExperimentController::onLearnerFailed, q);
    connect(m_learner, &LearnerWorker::checkpointSaved, this,
            &ExperimentController::checkpointWritten, q);
    connect(
        m_recorder, &Recorder::error, this, [this](const QString& m) { emit error(m); }, q);
    // A write that failed for good ends the session now, not after the protocol:
    // what is committed stays, and the session resumes once the cause is gone.
    connect(
        m_recorder, &Recorder::writeFailed, this,
        [this](const QString& m) {
            if (m_failure.isEmpty())
                m_failure = QStringLiteral("the study database cannot be written: %1").arg(m);
            abort();
        },
        q);
    if (threaded) {
        connect(m_loop, &ControlLoop::segmentFinished, this, &ExperimentController::segmentDone, q);
        connect(
            m_learner, &LearnerWorker::burstFinished, this,
            [this](int, qint64 count, bool ok) {
                m_updatesDone = count;
                stageDone(ok && m_failure.isEmpty(), m_failure.isEmpty()
                                                         ? QStringLiteral("the learner was stopped")
                                                         : m_failure);
            },
            q);
    }
}

void ExperimentController::onLearnerFailed(const QString& message) {
    m_failure = message;
    emit error(message);
    // A failed checkpoint (a full disk) sends no checkpointSaved: end the
    // stage here, or the session would wait for it forever, deaf to signals.
    if (m_threaded && m_running && m_stage < m_stages.size() &&
        m_stages[m_stage].kind == Stage::Checkpoint)
        stageDone(false, message);
}

double ExperimentController::etaSeconds(int stepsLeftInSegment) const {
    // Steps and updates still to come, at the rates measured so far (or a
    // guess before the first measurement).
    qint64 steps = stepsLeftInSegment;
    qint64 updates = m_updatesLeft;
    const int cap = m_setup.protocol.episodeStepCap;
    for (std::size_t i = m_stage + 1; i < m_stages.size(); ++i) {
        const Stage& s = m_stages[i];
        steps += s.steps + static_cast<qint64>(s.episodes) * cap / 2;
        updates += s.updates + static_cast<qint64>(std::llround(s.updatesPerStep * s.steps));
    }
    const double stepS =
        m_stepSeconds > 0 ? m_stepSeconds : (m_loop && m_loop->config().realTime ? 0.2 : 2e-4);
    const double updateS = m_updateSeconds > 0 ? m_updateSeconds : 4e-4;
    return static_cast<double>(steps) * stepS + static_cast<double>(updates) * updateS;
}

void ExperimentController::emitProgress(const QString& activity, int block, Phase phase, int step,
                                        int planned) {
    SessionProgress p;
    p.activity = activity;
    p.phase = phase;
    p.block = block;
    p.blocks = static_cast<int>(m_setup.protocol.blocks.size());
    p.step = step;
    p.stepsPlanned = planned;
    p.updates = m_updatesDone;
    p.updatesPlanned = m_setup.protocol.totalUpdates();
    if (activity != QLatin1String("updates") && step > 0) {
        const double elapsed = m_stageTimer.nsecsElapsed() * 1e-9;
        // Blend this segment's rate into the session's.
        const double rate = elapsed / step;
        m_stepSeconds = m_stepSeconds > 0 ? 0.8 * m_stepSeconds + 0.2 * rate : rate;
    }
    p.etaSeconds = etaSeconds(std::max(planned - step, 0));
    emit progress(p);
}

void ExperimentController::segmentDone(const SegmentResult& result) {
    m_segmentInFlight = false;
    m_overruns += result.overruns;
    ++m_segmentsDone;
    if (result.completed && result.phase == Phase::Test) {
        LearningCurvePoint point;
        point.block = result.block;
        point.interactionSteps = m_setup.protocol.cumulativeInteractionSteps(result.block);
        point.test = summarize(result.scores);
        m_curve.erase(
            std::remove_if(m_curve.begin(), m_curve.end(),
                           [&](const LearningCurvePoint& c) { return c.block == result.block; }),
            m_curve.end());
        m_curve.push_back(point);
        std::sort(m_curve.begin(), m_curve.end(),
                  [](const LearningCurvePoint& a, const LearningCurvePoint& b) {
                      return a.block < b.block;
                  });
        emit learningCurveUpdated(m_curve);
    }
    if (m_segmentHook)
        m_segmentHook(m_segmentsDone);
    if (m_threaded) {
        const Stage& stage = m_stages[m_stage];
        if (stage.kind == Stage::ConcurrentTrain && result.completed) {
            m_stageTimer.restart();
            QMetaObject::invokeMethod(
                m_learner, [l = m_learner] { l->endConcurrent(); }, Qt::QueuedConnection);
            return;
        }
        stageDone(result.completed && m_failure.isEmpty(),
                  m_failure.isEmpty() ? result.error : m_failure);
    }
}

void ExperimentController::checkpointWritten(int block, const QString& path) {
    qint64 size = 0;
    const QString sha = fileSha256(path, &size);
    writeEngineState(block, sha);
    if (!m_failure.isEmpty()) {
        if (m_threaded)
            stageDone(false, m_failure);
        return;
    }
    CheckpointRecord ck;
    ck.sessionId = m_sessionId;
    ck.attempt = m_attempt;
    ck.block = block;
    ck.path = QFileInfo(path).absoluteFilePath();
    ck.sha256 = sha; // empty: the recorder tries again and reports it
    ck.sizeBytes = sha.isEmpty() ? 0 : size;
    ck.created = QDateTime::currentDateTimeUtc();
    m_session.lastCompletedBlock = block;
    m_session.status = SessionStatus::Running;
    m_session.attempt = m_attempt;
    if (m_threaded) {
        QMetaObject::invokeMethod(
            m_recorder,
            [r = m_recorder, ck, s = m_session] {
                r->recordCheckpoint(ck);
                r->recordSessionState(s);
            },
            Qt::QueuedConnection);
        stageDone(true, {});
    } else {
        m_recorder->recordCheckpoint(ck);
        m_recorder->recordSessionState(m_session);
    }
}

bool ExperimentController::runStageSync(const Stage& stage) {
    m_stageTimer.start();
    switch (stage.kind) {
    case Stage::Segment: {
        m_segmentInFlight = true;
        const SegmentResult r = m_loop->runSegment(planFor(stage));
        segmentDone(r);
        if (!r.completed && m_failure.isEmpty())
            m_failure = r.error;
        return r.completed && m_failure.isEmpty();
    }
    case Stage::ConcurrentTrain: {
        m_learner->beginConcurrent(stage.block, stage.updatesPerStep);
        m_segmentInFlight = true;
        const SegmentResult r = m_loop->runSegment(planFor(stage));
        segmentDone(r);
        m_learner->endConcurrent();
        if (!r.completed && m_failure.isEmpty())
            m_failure = r.error;
        return r.completed && m_failure.isEmpty();
    }
    case Stage::Burst: {
        m_updatesLeft = stage.updates;
        const bool ok = m_learner->runBurst(stage.block, stage.updates);
        m_updatesLeft = 0;
        m_updatesDone = static_cast<qint64>(m_learner->agent().updateCount());
        if (!ok && m_failure.isEmpty())
            m_failure = QStringLiteral("the learner was stopped");
        return ok && m_failure.isEmpty();
    }
    case Stage::Checkpoint:
        emitProgress(QStringLiteral("checkpoint"), stage.block, Phase::Train, 0, 0);
        m_learner->saveCheckpoint(stage.block, checkpointPath(stage.block));
        // Each block's rows reach the disk with its milestone.
        m_recorder->flush();
        return m_failure.isEmpty();
    }
    return false;
}

SessionOutcome ExperimentController::run() {
    if (!m_prepared || m_running)
        throw SessionError("run(): prepare a session first (and run it once)");
    m_threaded = false;
    m_running = true;
    m_wall.start();
    wire(false);
    m_session.status = SessionStatus::Running;
    m_recorder->recordSessionState(m_session);
    recordStartEvents();
    QElapsedTimer sinceFlush;
    sinceFlush.start();
    // Without an event loop the recorder's timer cannot fire: commit here
    // at least every second, at episode ends.
    auto c = connect(m_loop, &ControlLoop::episodeFinished, this, [this, &sinceFlush] {
        if (sinceFlush.elapsed() >= 1000) {
            m_recorder->flush();
            sinceFlush.restart();
        }
    });
    bool ok = true;
    for (; m_stage < m_stages.size(); ++m_stage) {
        if (m_stopRequested || !runStageSync(m_stages[m_stage])) {
            ok = false;
            break;
        }
    }
    disconnect(c);
    finish(ok, ok ? QString() : (m_failure.isEmpty() ? QStringLiteral("aborted") : m_failure));
    return m_outcome;
}

void ExperimentController::start() {
    if (!m_prepared || m_running) {
        emit error(QStringLiteral("start(): prepare a session first (and start it once)"));
        return;
    }
    m_threaded = true;
    m_running = true;
    m_wall.start();
    m_learner->setSynchronous(false);
    m_loopThread = new QThread(this);
    m_loopThread->setObjectName("cotilt-loop");
    m_learnerThread = new QThread(this);
    m_learnerThread->setObjectName("cotilt-learner");
    m_recorderThread = new QThread(this);
    m_recorderThread->setObjectName("cotilt-recorder");
    m_loop->moveToThread(m_loopThread);
    m_learner->moveToThread(m_learnerThread);
    m_recorder->moveToThread(m_recorderThread);
    connect(m_loopThread, &QThread::finished, m_loop, &QObject::deleteLater);
    connect(m_learnerThread, &QThread::finished, m_learner, &QObject::deleteLater);
    connect(m_recorderThread, &QThread::finished, m_recorder, &QObject::deleteLater);
    wire(true);
    // QThread's priorities do nothing under Linux's normal scheduler, so the
    // learner lowers its own nice value: an update burst then takes only the
    // CPU the control loop and the GUI leave (threads the learner starts
    // later inherit it).
    connect(
        m_learnerThread, &QThread::started, m_learnerThread,
        [] {
#ifdef __linux__
            (void)setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), 10);
#endif
        },
        Qt::DirectConnection);
    m_loopThread->start(QThread::TimeCriticalPriority);
    m_learnerThread->start(QThread::LowPriority);
    m_recorderThread->start();
    m_session.status = SessionStatus::Running;
    QMetaObject::invokeMethod(
        m_recorder, [r = m_recorder, s = m_session] { r->recordSessionState(s); },
        Qt::QueuedConnection);
    recordStartEvents();
    dispatchStage();
}

void ExperimentController::dispatchStage() {
    if (m_stopRequested) {
        finish(false, m_failure.isEmpty() ? QStringLiteral("aborted") : m_failure);
        return;
    }
    if (m_stage >= m_stages.size()) {
        finish(true, {});
        return;
    }
    const Stage stage = m_stages[m_stage];
    m_stageTimer.start();
    switch (stage.kind) {
    case Stage::Segment: {
        const SegmentPlan plan = planFor(stage);
        m_segmentInFlight = true;
        QMetaObject::invokeMethod(
            m_loop, [l = m_loop, plan] { l->startSegment(plan); }, Qt::QueuedConnection);
        break;
    }
    case Stage::ConcurrentTrain: {
        const SegmentPlan plan = planFor(stage);
        const int block = stage.block;
        const double ratio = stage.updatesPerStep;
        QMetaObject::invokeMethod(
            m_learner, [l = m_learner, block, ratio] { l->beginConcurrent(block, ratio); },
            Qt::QueuedConnection);
        m_segmentInFlight = true;
        QMetaObject::invokeMethod(
            m_loop, [l = m_loop, plan] { l->startSegment(plan); }, Qt::QueuedConnection);
        break;
    }
    case Stage::Burst: {
        m_updatesLeft = stage.updates;
        const int block = stage.block;
        const qint64 n = stage.updates;
        QMetaObject::invokeMethod(
            m_learner, [l = m_learner, block, n] { l->startBurst(block, n); },
            Qt::QueuedConnection);
        break;
    }
    case Stage::Checkpoint: {
        emitProgress(QStringLiteral("checkpoint"), stage.block, Phase::Train, 0, 0);
        const int block = stage.block;
        const QString path = checkpointPath(block);
        QMetaObject::invokeMethod(
            m_learner, [l = m_learner, block, path] { l->saveCheckpoint(block, path); },
            Qt::QueuedConnection);
        break;
    }
    }
}

void ExperimentController::stageDone(bool ok, const QString& message) {
    if (!m_running)
        return;
    m_updatesLeft = 0;
    if (!ok || m_stopRequested) {
        finish(false, !m_failure.isEmpty()
                          ? m_failure
                          : (message.isEmpty() ? QStringLiteral("aborted") : message));
        return;
    }
    ++m_stage;
    dispatchStage();
}

void ExperimentController::finish(bool completed, const QString& message) {
    if (!m_running)
        return;
    m_running = false;
    m_session.status = completed ? SessionStatus::Completed : SessionStatus::Interrupted;
    m_session.attempt = m_attempt;
    if (completed)
        m_session.ended = QDateTime::currentDateTimeUtc();
    m_outcome.sessionId = m_sessionId;
    m_outcome.attempt = m_attempt;
    m_outcome.completed = completed;
    m_outcome.status = m_session.status;
    m_outcome.message = message;
    m_outcome.learningCurve = m_curve;
    m_outcome.wallSeconds = m_wall.nsecsElapsed() * 1e-9;
    m_outcome.overruns = m_overruns;
    if (m_threaded) {
        m_loop->requestAbort();
        m_learner->requestAbort();
        m_loopThread->quit();
        m_learnerThread->quit();
        m_loopThread->wait();
        m_learnerThread->wait();
        m_loop = nullptr;
        m_learner = nullptr;
        bool flushed = false;
        QMetaObject::invokeMethod(
            m_recorder, [r = m_recorder, s = m_session] { r->recordSessionState(s); },
            Qt::BlockingQueuedConnection);
        QMetaObject::invokeMethod(
            m_recorder, [r = m_recorder, &flushed] { flushed = r->flushAndStop(); },
            Qt::BlockingQueuedConnection);
        m_recorderThread->quit();
        m_recorderThread->wait();
        m_recorder = nullptr;
        m_loopThread = m_learnerThread = m_recorderThread = nullptr;
        if (!flushed && completed) {
            m_outcome.completed = false;
            m_outcome.message =
                QStringLiteral("the last rows could not be written to %1").arg(m_dbPath);
        }
    } else {
        m_recorder->recordSessionState(m_session);
        if (!m_recorder->flushAndStop() && completed) {
            m_outcome.completed = false;
            m_outcome.message =
                QStringLiteral("the last rows could not be written to %1").arg(m_dbPath);
        }
    }
    emit sessionFinished(m_outcome);
}

void ExperimentController::pause() {
    if (m_loop)
        m_loop->requestPause();
}

void ExperimentController::resume() {
    if (m_loop)
        m_loop->requestResume();
}

void ExperimentController::abort() {
    m_stopRequested = true;
    if (m_loop)
        m_loop->requestAbort();
    if (m_learner)
        m_learner->requestAbort();
}

void ExperimentController::emergencyStop() {
    m_stopRequested = true;
    if (m_loop)
        m_loop->emergencyStop(QStringLiteral("emergency stop from the experimenter"));
    if (m_learner)
        m_learner->requestAbort();
    // A segment in flight records its own "e-stop" event; between segments
    // (an update burst, a checkpoint) nothing would, so it is recorded here.
    if (m_running && !m_segmentInFlight && m_recorder) {
        EventRecord e;
        e.sessionId = m_sessionId;
        e.attempt = m_attempt;
        e.time = QDateTime::currentDateTimeUtc();
        e.type = QStringLiteral("e-stop");
        e.detail = QStringLiteral("emergency stop between segments: the environment was told to "
                                  "stop and the session was ended");
        recordOwnEvent(e);
    }
}

} // namespace cotilt::app
