// cotilt-run from the outside (acceptance 4 of issue 4 and the exit codes of
// docs/running.md): invalid protocol files, an
// unwritable database path and a database of a newer schema each give their
// clear message and distinct code and write nothing; a good run exits 0 with
// its summary, progress and CSVs.

#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/sac_spec.h"
#include "cotilt/app/study_database.h"
#include "cotilt/robot/rig_calibration.h"
#include "cotilt/robot/rig_environment.h"
#include "support/run_program.h"
#include "support/session_support.h"

#include <QCryptographicHash>
#include <QFile>
#include <QMap>
#include <QProcess>
#include <QRegularExpression>
#include <QSqlQuery>
#include <QTemporaryDir>
#include <QtTest>

using namespace cotilt;
using namespace cotilt::app;

namespace {

using Run = cotilt::testing::ProgramRun;

Run cotiltRun(const QStringList& args, int timeoutMs = 60000) {
    return cotilt::testing::runProgram(COTILT_RUN_BINARY, args, timeoutMs);
}

void writeFile(const QString& path, const QByteArray& text) {
    QVERIFY2(cotilt::testing::writeTextFile(path, text), qPrintable(path));
}

QByteArray sha(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return {};
    return QCryptographicHash::hash(f.readAll(), QCryptographicHash::Sha256);
}

// The files a run leaves in `dir` besides the ones named.
QStringList leftovers(const QString& dir, const QStringList& expected) {
    QStringList found = QDir(dir).entryList(QDir::AllEntries | QDir::NoDotAndDotDot);
    for (const QString& e : expected)
        found.removeAll(e);
    return found;
}

} // namespace

class TestCli : public QObject {
    Q_OBJECT
private slots:
    void helpListsOptionsAndExitCodes() {
        const Run r = cotiltRun({"--help"});
        QCOMPARE(r.exitCode, 0);
        for (const char* option :
             {"--protocol", "--layout", "--partner", "--preset", "--subjects", "--seed", "--db",
              "--csv-dir", "--resume", "--hh-partner", "exit codes"})
            QVERIFY2(r.out.contains(option), option);
        // The presets and the default come from agent::SacConfig, not from a copy.
        const QString presets =
            QStringLiteral("agent hyper-parameters: paper | paper-n3 | "
                           "paper-n3-droq | paper-n3-lft | paper-n3-lft-unstick | sb3 [%1]")
                .arg(app::defaultPresetName());
        QVERIFY2(r.out.contains(presets), qPrintable(r.out));
        // So do the --sac fields: every one the parser knows is listed.
        for (const QString& field : app::sacOverrideFields())
            QVERIFY2(r.out.contains(QRegularExpression("\\s" + field + "\\s")), qPrintable(field));
    }

    void badArgumentsExitTwoAndWriteNothing_data() {
        QTest::addColumn<QStringList>("args");
        QTest::addColumn<QString>("mentions");
        QTest::newRow("unknown option") << QStringList{"--speed", "3"} << "--speed";
        QTest::newRow("missing value") << QStringList{"--seed"} << "--seed";
        QTest::newRow("subjects not a number") << QStringList{"--subjects", "ten"} << "--subjects";
        QTest::newRow("subjects zero") << QStringList{"--subjects", "0"} << "--subjects";
        QTest::newRow("unknown partner") << QStringList{"--partner", "wizard"} << "wizard";
        QTest::newRow("bad partner parameter")
            << QStringList{"--partner", "novice:delay=x"} << "delay";
        QTest::newRow("unknown preset") << QStringList{"--preset", "turbo"} << "turbo";
        // The human-human partner: a person at the GUI, or the rig's hand tray, is refused.
        QTest::newRow("unknown hh partner")
            << QStringList{"--hh-partner", "expert"} << "--hh-partner: 'expert'";
        QTest::newRow("hh partner at the keys")
            << QStringList{"--hh-partner", "keyboard-ad"}
            << "--hh-partner: 'keyboard-ad' is a person at the GUI";
        QTest::newRow("hh partner gamepad")
            << QStringList{"--hh-partner", "gamepad"} << "--hh-partner: 'gamepad'";
        QTest::newRow("hh partner hand tray off the rig")
            << QStringList{"--hh-partner", "mocap-expert"} << "needs --backend rig";
    }
    void badArgumentsExitTwoAndWriteNothing() {
        QFETCH(QStringList, args);
        QFETCH(QString, mentions);
        QTemporaryDir dir;
        const Run r = cotiltRun(
            args + QStringList{"--protocol", "smoke", "--db", dir.filePath("study.sqlite")});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.contains(mentions), qPrintable(r.err));
        QCOMPARE(leftovers(dir.path(), {}), QStringList{});
    }

    void invalidProtocolFilesExitThreeNamingTheFieldAndWriteNothing_data() {
        QTest::addColumn<QByteArray>("json");
        QTest::addColumn<QString>("mentions");
        QTest::newRow("not JSON") << QByteArray("{ blocks: [") << "bad.json";
        QTest::newRow("negative test trials")
            << QByteArray(
                   R"({"name":"bad","schedule":"offline","blocks":[{"interactionSteps":0,"offlineUpdates":0,)"
                   R"("testTrials":-2,"probeTrials":0,"randomAgent":true}],"humanHumanTrials":0})")
            << "testTrials";
        QTest::newRow("no blocks")
            << QByteArray(R"({"name":"bad","schedule":"offline","blocks":[]})") << "blocks";
        QTest::newRow("unknown schedule")
            << QByteArray(
                   R"({"name":"bad","schedule":"sometimes","blocks":[{"interactionSteps":0,"offlineUpdates":0,)"
                   R"("testTrials":2,"probeTrials":0,"randomAgent":true}]})")
            << "schedule";
    }
    void invalidProtocolFilesExitThreeNamingTheFieldAndWriteNothing() {
        QFETCH(QByteArray, json);
        QFETCH(QString, mentions);
        QTemporaryDir dir;
        writeFile(dir.filePath("bad.json"), json);
        const Run r = cotiltRun(
            {"--protocol", dir.filePath("bad.json"), "--db", dir.filePath("study.sqlite")});
        QCOMPARE(r.exitCode, 3);
        QVERIFY2(r.err.contains(mentions), qPrintable(r.err));
        QVERIFY2(r.err.contains("bad.json"), qPrintable(r.err)); // the file is named
        QCOMPARE(leftovers(dir.path(), {"bad.json"}), QStringList{});
    }

    void unknownProtocolAndBadLayoutExitThree() {
        QTemporaryDir dir;
        Run r = cotiltRun({"--protocol", "exp9", "--db", dir.filePath("study.sqlite")});
        QCOMPARE(r.exitCode, 3);
        QVERIFY2(r.err.contains("exp9") && r.err.contains("exp1"),
                 qPrintable(r.err)); // lists the shipped ones
        writeFile(dir.filePath("tray.json"),
                  R"({"goal": {"centre_m": [0.5, 0.5], "radius_m": 0.02}})");
        r = cotiltRun({"--protocol", "smoke", "--layout", dir.filePath("tray.json"), "--db",
                       dir.filePath("study.sqlite")});
        QCOMPARE(r.exitCode, 3);
        QVERIFY2(r.err.contains("tray.json"), qPrintable(r.err));
        QCOMPARE(leftovers(dir.path(), {"tray.json"}), QStringList{});
    }

    void unwritableDatabaseExitsFourAndWritesNothing() {
        QTemporaryDir dir;
        writeFile(dir.filePath("plain-file"), "not a folder");
        // The database's folder would have to be made inside a regular file
        // (this holds even for root, unlike a permission check).
        const QString db = dir.filePath("plain-file/study.sqlite");
        const Run r = cotiltRun({"--protocol", "smoke", "--db", db});
        QCOMPARE(r.exitCode, 4);
        QVERIFY2(r.err.contains("plain-file"), qPrintable(r.err));
        QCOMPARE(leftovers(dir.path(), {"plain-file"}), QStringList{});
        QCOMPARE(sha(dir.filePath("plain-file")),
                 QCryptographicHash::hash("not a folder", QCryptographicHash::Sha256));
    }

    void newerSchemaExitsFourAndLeavesTheFileAlone() {
        QTemporaryDir dir;
        const QString path = dir.filePath("future.sqlite");
        {
            StudyDatabase db(path);
            QSqlQuery q(db.connection());
            QVERIFY(
                q.exec(QStringLiteral("UPDATE meta SET value = '%1' WHERE key = 'schema_version'")
                           .arg(StudyDatabase::currentSchemaVersion() + 1)));
        }
        const QStringList before = QDir(dir.path()).entryList(QDir::Files);
        const QByteArray hash = sha(path);
        const Run r = cotiltRun({"--protocol", "smoke", "--db", path});
        QCOMPARE(r.exitCode, 4);
        QVERIFY2(r.err.contains("future.sqlite"), qPrintable(r.err));
        QVERIFY2(r.err.contains(QString::number(StudyDatabase::currentSchemaVersion() + 1)),
                 qPrintable(r.err));
        QCOMPARE(sha(path), hash);
        // Nothing else is written, not even the empty write-ahead log and
        // shared-memory index a reader of a WAL-mode file makes.
        QCOMPARE(leftovers(dir.path(), before), QStringList{});
    }

    void notAStudyDatabaseExitsFour() {
        QTemporaryDir dir;
        const QString path = dir.filePath("other.sqlite");
        writeFile(path, QByteArray("this is not SQLite at all, just text that happens to be here\n")
                            .repeated(20));
        const QByteArray hash = sha(path);
        const Run r = cotiltRun({"--protocol", "smoke", "--db", path});
        QCOMPARE(r.exitCode, 4);
        QVERIFY2(r.err.contains("other.sqlite"), qPrintable(r.err));
        QCOMPARE(sha(path), hash);
    }

    void goodRunExitsZeroWithSummaryProgressAndCsv() {
        QTemporaryDir dir;
        const QString db = dir.filePath("study.sqlite");
        const Run r = cotiltRun({"--protocol", "smoke", "--partner", "expert", "--seed", "2",
                                 "--db", db, "--csv-dir", dir.filePath("csv")});
        QCOMPARE(r.exitCode, 0);
        QVERIFY2(r.out.contains("learning curve"), qPrintable(r.out));
        QVERIFY2(r.out.contains("human-agent") && r.out.contains("human-human"), qPrintable(r.out));
        QVERIFY2(r.err.contains("ETA") || r.err.contains("completed"), qPrintable(r.err));
        QVERIFY(QFileInfo::exists(dir.filePath("csv/episodes.csv")));
        {
            StudyDatabase study(db);
            QCOMPARE(study.sessions().size(), 1);
            QCOMPARE(study.sessions().front().status, SessionStatus::Completed);
            QCOMPARE(study.sessions().front().partner, QString("expert"));
            // No --preset: the default, chosen on the robustness suite
            // (docs/learner-robustness.md), is what the session records.
            QCOMPARE(study.sessions().front().preset, QString("paper-n3-lft-unstick"));
        }
        // --resume on a finished study has nothing left to run.
        const Run again = cotiltRun({"--protocol", "smoke", "--db", db, "--resume"});
        QCOMPARE(again.exitCode, 0);
        StudyDatabase study(db);
        QCOMPARE(study.sessions().size(), 1);
    }

    void summaryCountsTheUnstickSpells() {
        // Block 1's training samples the policy and its two test trials use
        // the mean, with both unstick rules at 2 steps: the summary's lines
        // are the database's events, by phase.
        QTemporaryDir dir;
        const QString protocol = dir.filePath("mean-tests.json");
        QFile in(QDir(COTILT_RESOURCES_DIR).filePath("protocols/smoke.json"));
        QVERIFY(in.open(QIODevice::ReadOnly));
        QByteArray json = in.readAll();
        const qsizetype second = json.lastIndexOf("\"randomAgent\": true");
        QVERIFY(second > json.indexOf("\"randomAgent\": true"));
        json.replace(second, qsizetype(strlen("\"randomAgent\": true")), "\"randomAgent\": false");
        writeFile(protocol, json);
        const QString db = dir.filePath("study.sqlite");
        const Run r = cotiltRun({"--protocol", protocol, "--partner", "expert", "--seed", "3",
                                 "--sac", "testUnstickSteps=2,trainUnstickSteps=2", "--db", db});
        QCOMPARE(r.exitCode, 0);
        StudyDatabase study(db);
        const qint64 id = study.sessions().front().id;
        QMap<qint64, EpisodeRecord> episodes;
        for (const EpisodeRecord& e : study.episodes(id))
            episodes.insert(e.seq, e);
        int spells[2] = {0, 0}; // test, training
        QSet<qint64> trials[2];
        int count[2] = {0, 0};
        for (const EpisodeRecord& e : episodes)
            if (e.phase == Phase::Train || e.phase == Phase::Test)
                ++count[e.phase == Phase::Train ? 1 : 0];
        for (const EventRecord& e : study.events(id))
            if (e.type == "unstick") {
                const int k = episodes[e.episodeSeq].phase == Phase::Train ? 1 : 0;
                ++spells[k];
                trials[k].insert(e.episodeSeq);
            }
        QVERIFY2(spells[0] > 0 && spells[1] > 0, qPrintable(r.out));
        QCOMPARE(count[0], 4);
        const QString tests = QString("unstick: %1 spell(s) in %2 of 4 test trials")
                                  .arg(spells[0])
                                  .arg(trials[0].size());
        const QString training = QString("unstick: %1 spell(s) in %2 of %3 training trials")
                                     .arg(spells[1])
                                     .arg(trials[1].size())
                                     .arg(count[1]);
        QVERIFY2(r.out.contains(tests), qPrintable(tests + "\n" + r.out));
        QVERIFY2(r.out.contains(training), qPrintable(training + "\n" + r.out));
    }

    void rigSessionResumeNamesTheFlagsAndChecksTheCalibration() {
        QTemporaryDir dir;
        const QString db = dir.filePath("study.sqlite");
        const QString calibration = dir.filePath("rig-calibration.json");
        QString error;
        QVERIFY2(robot::RigCalibration{}.save(calibration, &error), qPrintable(error));
        // A rig session that stopped at its first segment (the rig was not
        // there), as recorded by a run on hosts 10.0.0.5 and 10.0.0.6.
        qint64 id = 0;
        {
            {
                StudyDatabase d(db);
                SubjectRecord r;
                r.code = "S01";
                d.addSubject(r);
            }
            robot::RigEnvironmentSettings rig;
            rig.rig.robotHost = "10.0.0.5";
            rig.rig.mocap.server = QHostAddress("10.0.0.6");
            SessionSetup setup;
            setup.protocol = loadProtocol("smoke", COTILT_RESOURCES_DIR);
            setup.layout = testing::paperLayout();
            setup.partner = PartnerChoice::parse("mocap");
            setup.backend = Backend::Rig;
            setup.environmentFactory = [](quint64) -> std::unique_ptr<sim::Environment> {
                throw std::runtime_error("rig: not ready (no robot in this test)");
            };
            setup.backendConfig = robot::rigDescription(rig, calibration);
            ExperimentController c(db);
            id = c.prepareSession(StudyDatabase(db).subjectByCode("S01")->id, setup);
            QVERIFY(!c.run().completed);
        }
        QCOMPARE(StudyDatabase(db).session(id)->status, SessionStatus::Interrupted);
        const QByteArray before = sha(db);

        // Without the rig's flags: exit 2, naming them with the recorded values.
        Run r = cotiltRun({"--db", db, "--resume"});
        qInfo("%s", qPrintable(r.err.trimmed()));
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.contains("--backend rig --robot 10.0.0.5 --mocap 10.0.0.6 --calibration " +
                                QFileInfo(calibration).absoluteFilePath()),
                 qPrintable(r.err));

        // Another calibration file: refused (exit 1), naming both, nothing written.
        const QString other = dir.filePath("other-calibration.json");
        robot::RigCalibration changed;
        changed.study = "recalibrated";
        QVERIFY2(changed.save(other, &error), qPrintable(error));
        r = cotiltRun({"--db", db, "--resume", "--backend", "rig", "--robot", "127.0.0.1",
                       "--mocap", "127.0.0.1", "--calibration", other});
        qInfo("%s", qPrintable(r.err.trimmed()));
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(r.err.contains("calibration") && r.err.contains("--accept-calibration-change"),
                 qPrintable(r.err));
        QCOMPARE(StudyDatabase(db).session(id)->attempt, 0);

        // A sim session is never continued on the rig.
        QTemporaryDir simDir;
        const QString simDb = simDir.filePath("study.sqlite");
        {
            {
                StudyDatabase d(simDb);
                SubjectRecord subject;
                subject.code = "S01";
                d.addSubject(subject);
            }
            SessionSetup setup;
            setup.protocol = loadProtocol("smoke", COTILT_RESOURCES_DIR);
            setup.layout = testing::paperLayout();
            ExperimentController c(simDb);
            c.prepareSession(StudyDatabase(simDb).subjectByCode("S01")->id, setup);
        }
        r = cotiltRun({"--db", simDb, "--resume", "--backend", "rig"});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.contains("simulated tray"), qPrintable(r.err));
    }

    void unwritableCsvFolderExitsFive() {
        QTemporaryDir dir;
        writeFile(dir.filePath("plain-file"), "x");
        const Run r = cotiltRun({"--protocol", "smoke", "--db", dir.filePath("study.sqlite"),
                                 "--csv-dir", dir.filePath("plain-file/csv")});
        QCOMPARE(r.exitCode, 5);
        QVERIFY2(r.err.contains("plain-file"), qPrintable(r.err));
    }
};

QTEST_GUILESS_MAIN(TestCli)
#include "test_cli.moc"
