// The transfer of an agent from the outside (docs/transfer.md): cotilt-run
// --init-from and --init-chain, their refusals (nothing written), and a
// short deterministic smoke of `cotilt-bench transfer`.

#include "cotilt/app/study_database.h"
#include "support/run_program.h"

#include <QDir>
#include <QFileInfo>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QtTest>

using namespace cotilt;
using namespace cotilt::app;

namespace {

using Run = cotilt::testing::ProgramRun;

Run cotiltRun(const QStringList& args) {
    return cotilt::testing::runProgram(COTILT_RUN_BINARY, args, 120000);
}

std::vector<QJsonObject> records(const QString& out, const QString& figure) {
    std::vector<QJsonObject> v;
    for (const QString& line : out.split('\n', Qt::SkipEmptyParts)) {
        const QJsonObject o = QJsonDocument::fromJson(line.toUtf8()).object();
        if (o.value("figure").toString() == figure)
            v.push_back(o);
    }
    return v;
}

} // namespace

class TestTransferCli : public QObject {
    Q_OBJECT
    QTemporaryDir m_dir;
    QString m_chainDb;

private slots:
    void chainStartsEachSubjectFromThePrevious() {
        m_chainDb = m_dir.filePath("chain.sqlite");
        const Run r =
            cotiltRun({"--protocol", "smoke", "--subjects", "3", "--init-chain", "--init-replay",
                       "yes", "--db", m_chainDb, "--csv-dir", m_dir.filePath("csv")});
        QVERIFY2(r.exitCode == 0, qPrintable(r.err));
        StudyDatabase db(m_chainDb);
        const auto sessions = db.sessions();
        QCOMPARE(sessions.size(), 3);
        QVERIFY(db.agentInit(sessions[0].id).fromScratch());
        for (int k = 1; k < 3; ++k) {
            const AgentInit init = db.agentInit(sessions[k].id);
            QCOMPARE(init.source, QFileInfo(m_chainDb).absoluteFilePath());
            QCOMPARE(init.session, sessions[k - 1].id);
            QCOMPARE(init.block, sessions[k - 1].lastCompletedBlock);
            QCOMPARE(init.replay, true);
            QCOMPARE(init.sha256, db.checkpointForBlock(init.session, init.block)->sha256);
        }
        QFile csv(m_dir.filePath("csv/sessions.csv"));
        QVERIFY(csv.open(QIODevice::ReadOnly));
        QVERIFY(QString::fromUtf8(csv.readAll()).contains(db.agentInit(sessions[2].id).sha256));
    }

    void initFromADatabaseSession() {
        const QString db = m_dir.filePath("one.sqlite");
        const Run r = cotiltRun(
            {"--protocol", "smoke", "--init-from", m_chainDb + ":2:0", "--db", db, "--seed", "5"});
        QVERIFY2(r.exitCode == 0, qPrintable(r.err));
        StudyDatabase study(db);
        const AgentInit init = study.agentInit(study.sessions().front().id);
        QCOMPARE(init.session, qint64(2));
        QCOMPARE(init.block, 0);
        QCOMPARE(init.replay, false);
    }

    void refusalsExitTwoAndWriteNothing_data() {
        QTest::addColumn<QStringList>("args");
        QTest::addColumn<QString>("mentions");
        QTest::newRow("missing db") << QStringList{"--init-from", "/nonexistent/x.sqlite:1"}
                                    << "--init-from: the study database";
        QTest::newRow("missing session")
            << QStringList{"--init-from", "CHAIN:42"} << "--init-from: no session 42";
        QTest::newRow("block not completed")
            << QStringList{"--init-from", "CHAIN:1:7"} << "has not completed block 7";
        QTest::newRow("other sizes")
            << QStringList{"--init-from", "CHAIN:1", "--sac", "hidden=64x64"} << "64,64";
        QTest::newRow("bad replay value")
            << QStringList{"--init-from", "CHAIN:1", "--init-replay", "perhaps"}
            << "--init-replay: 'perhaps' is not yes or no";
    }
    void refusalsExitTwoAndWriteNothing() {
        QFETCH(QStringList, args);
        QFETCH(QString, mentions);
        for (QString& a : args)
            a.replace("CHAIN", m_chainDb);
        QTemporaryDir dir;
        const QString db = dir.filePath("study.sqlite");
        const Run r = cotiltRun(args + QStringList{"--protocol", "smoke", "--db", db});
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.contains(mentions), qPrintable(r.err));
        QVERIFY(QDir(dir.path()).entryList(QDir::AllEntries | QDir::NoDotAndDotDot).isEmpty());
    }

    void benchSmoke() {
        const QStringList args = {"transfer",   "--subjects", "2",        "--protocol", "smoke",
                                  "--threaded", "0",          "--target", "20"};
        const Run r = cotilt::testing::runProgram(COTILT_BENCH_BINARY, args, 120000);
        QVERIFY2(r.exitCode == 0, qPrintable(r.err));
        const auto subjects = records(r.out, "transfer_subject");
        QCOMPARE(subjects.size(), std::size_t(4));
        std::map<QString, QJsonObject> by;
        for (const QJsonObject& o : subjects) {
            for (const char* key : {"arm", "subject", "partner", "seed", "session", "init_session",
                                    "block0_mean", "steps_to_target", "final_mean", "completed"})
                QVERIFY2(o.contains(key), key);
            by[o.value("arm").toString() + o.value("subject").toVariant().toString()] = o;
        }
        // Subject 1 is one run shared by both arms; subject 2's transferred
        // agent starts from it, its scratch twin does not; same seeds.
        QCOMPARE(by["transfer1"].value("session"), by["scratch1"].value("session"));
        QCOMPARE(by["transfer2"].value("init_session").toInt(),
                 by["scratch1"].value("session").toInt());
        QCOMPARE(by["scratch2"].value("init_session").toInt(), -1);
        QCOMPARE(by["transfer2"].value("seed"), by["scratch2"].value("seed"));
        QVERIFY(by["transfer2"].value("partner") != by["transfer1"].value("partner"));
        const auto summary = records(r.out, "transfer_summary");
        QCOMPARE(summary.size(), std::size_t(1));
        for (const char* key :
             {"subjects", "compared", "target", "init_replay", "scratch_median_steps_to_target",
              "transfer_median_steps_to_target", "scratch_median_final", "transfer_median_final",
              "scratch_reached", "transfer_reached"})
            QVERIFY2(summary[0].contains(key), key);
        QCOMPARE(summary[0].value("compared").toInt(), 1);
        // Deterministic: the same run again prints the same figures.
        const Run again = cotilt::testing::runProgram(COTILT_BENCH_BINARY, args, 120000);
        QCOMPARE(records(again.out, "transfer_subject").size(), std::size_t(4));
        for (const QJsonObject& o : records(again.out, "transfer_subject"))
            QCOMPARE(
                o.value("final_mean"),
                by[o.value("arm").toString() + o.value("subject").toVariant().toString()].value(
                    "final_mean"));
        const Run bad = cotilt::testing::runProgram(
            COTILT_BENCH_BINARY, {"transfer", "--init-replay", "sometimes"}, 30000);
        QCOMPARE(bad.exitCode, 2);
        QVERIFY(bad.err.contains("--init-replay"));
    }
};

QTEST_GUILESS_MAIN(TestTransferCli)
#include "test_transfer_cli.moc"
