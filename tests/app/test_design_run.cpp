// Issue 11: `cotilt-run --design FILE` runs a whole simulated study from a
// study design. Ten subjects counterbalanced: half run the human–human trials
// before learning, the summary compares per order group as well as per
// subject, and the order is stored and exported. A design study interrupted
// by SIGTERM and finished by `--resume` alone keeps every subject's order.
// Bad designs are refused before anything is written.

#include "support/run_program.h"

#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QProcess>
#include <QRegularExpression>
#include <QSqlDatabase>
#include <QSqlError>
#include <QSqlQuery>
#include <QTemporaryDir>
#include <QtTest>

#include <signal.h>

namespace {

QByteArray design(int subjects, const char* order = "counterbalanced") {
    return QStringLiteral(R"({"name": "design-test", "protocol": "smoke", "layout": "paper",
  "preset": "paper", "humanHumanPartner": "simulated-expert", "subjects": %1,
  "order": "%2", "seed": 3})")
        .arg(subjects)
        .arg(QLatin1String(order))
        .toUtf8();
}

QString writeFile(const QTemporaryDir& dir, const QString& name, const QByteArray& text) {
    const QString path = dir.filePath(name);
    if (!cotilt::testing::writeTextFile(path, text))
        qFatal("cannot write %s", qPrintable(path));
    return path;
}

cotilt::testing::ProgramRun run(const QStringList& args) {
    return cotilt::testing::runProgram(COTILT_RUN_BINARY, args, 170000);
}

// The rows of `sql` over the database, fields joined by '|'; empty if it cannot be read.
QStringList rows(const QString& dbPath, const QString& sql) {
    QStringList out;
    {
        QSqlDatabase db = QSqlDatabase::addDatabase("QSQLITE", "rows");
        db.setDatabaseName(dbPath);
        db.setConnectOptions("QSQLITE_OPEN_READONLY;QSQLITE_BUSY_TIMEOUT=200");
        if (db.open()) {
            QSqlQuery q(db);
            if (q.exec(sql)) {
                while (q.next()) {
                    QStringList fields;
                    for (int i = 0; q.value(i).isValid(); ++i)
                        fields << q.value(i).toString();
                    out << fields.join('|');
                }
            }
            db.close();
        }
    }
    QSqlDatabase::removeDatabase("rows");
    return out;
}

// Per subject: its order, the placement in its session's protocol, and the
// block of its human–human trials.
QStringList ordersAndPlacements(const QString& db) {
    return rows(db, "SELECT su.code, m.value, "
                    "coalesce(json_extract(s.protocol_json, '$.humanHumanPlacement'), 'after'), "
                    "(SELECT group_concat(DISTINCT e.block) FROM episodes e WHERE e.session_id = "
                    "s.id AND e.phase = 'human-human' AND e.status = 'completed' AND "
                    "e.interrupted = 0), s.status FROM subjects su JOIN sessions s ON "
                    "s.subject_id = su.id LEFT JOIN meta m ON m.key = 'subject_order:' || su.code "
                    "ORDER BY su.code, s.id");
}

QString expectedRow(int k) {
    // Williams over two conditions: S01 AB, S02 BA, … (A: the protocol's own order).
    const bool hhFirst = k % 2 == 1;
    return QStringLiteral("S%1|%2|%3|%4|completed")
        .arg(k + 1, 2, 10, QChar('0'))
        .arg(hhFirst ? "HH-HA" : "HA-HH", hhFirst ? "before" : "after", hhFirst ? "0" : "2");
}

} // namespace

class TestDesignRun : public QObject {
    Q_OBJECT
    QTemporaryDir m_dir;

private slots:
    void tenSubjectsCounterbalanced() {
        const QString file = writeFile(m_dir, "ten.json", design(10));
        const QString db = m_dir.filePath("ten.sqlite");
        const QString csv = m_dir.filePath("ten-csv");
        const cotilt::testing::ProgramRun r = run({"--design", file, "--db", db, "--csv-dir", csv});
        QVERIFY2(r.exitCode == 0, qPrintable(r.err));

        QStringList want;
        for (int k = 0; k < 10; ++k)
            want << expectedRow(k);
        QCOMPARE(ordersAndPlacements(db), want);
        // Human–human first means before block 0's tests, in the order recorded.
        QCOMPARE(rows(db, "SELECT count(*) FROM sessions s WHERE (SELECT min(seq) FROM episodes "
                          "WHERE session_id = s.id AND phase = 'human-human') < (SELECT min(seq) "
                          "FROM episodes WHERE session_id = s.id AND phase = 'test')"),
                 QStringList{"5"});

        // The summary: the order per subject and per order group, five in each.
        QVERIFY2(r.out.contains(QRegularExpression(R"(\nS02\s+\S+\s+HH-HA\s)")), qPrintable(r.out));
        QVERIFY2(r.out.contains(QRegularExpression(R"(\nS01\s+\S+\s+HA-HH\s)")), qPrintable(r.out));
        QVERIFY2(r.out.contains(QRegularExpression(R"(\norder\s+subjects\s+human-agent)")),
                 qPrintable(r.out));
        QVERIFY2(r.out.contains(QRegularExpression(R"(\nHA-HH\s+5\s+\d)")), qPrintable(r.out));
        QVERIFY2(r.out.contains(QRegularExpression(R"(\nHH-HA\s+5\s+\d)")), qPrintable(r.out));

        // comparison.csv: the order on each of the subject's rows.
        QFile f(QDir(csv).filePath("comparison.csv"));
        QVERIFY(f.open(QIODevice::ReadOnly));
        // RFC 4180: lines end in CRLF.
        const QStringList lines =
            QString::fromUtf8(f.readAll()).split(QStringLiteral("\r\n"), Qt::SkipEmptyParts);
        QVERIFY(lines.front().endsWith(",order,x_partner"));
        QCOMPARE(lines.size(), 1 + 2 * 10);
        for (const QString& line : lines.mid(1)) {
            const QStringList fields = line.split(',');
            const int k = fields[0].mid(1).toInt() - 1;
            QCOMPARE(fields[fields.size() - 2],
                     k % 2 == 1 ? QStringLiteral("HH-HA") : QStringLiteral("HA-HH"));
            QCOMPARE(fields.back(), fields[2] == "human-agent"
                                        ? QStringLiteral("agent")
                                        : QStringLiteral("simulated-expert"));
        }
    }

    void interruptedDesignStudyResumesWithItsOrders() {
        const QString file = writeFile(m_dir, "four.json", design(4));
        for (int attempt = 1; attempt <= 4; ++attempt) {
            const QString db = m_dir.filePath(QStringLiteral("four-%1.sqlite").arg(attempt));
            QProcess p;
            p.setStandardOutputFile(QProcess::nullDevice());
            p.setStandardErrorFile(QProcess::nullDevice());
            p.start("nice", {"-n", "10", COTILT_RUN_BINARY, "--design", file, "--db", db,
                             "--commit-interval-ms", "10"});
            QVERIFY(p.waitForStarted(10000));
            // SIGTERM once the second subject's session has begun.
            QElapsedTimer clock;
            clock.start();
            bool sent = false;
            while (!p.waitForFinished(5) && clock.elapsed() < 120000) {
                if (rows(db, "SELECT count(*) FROM episodes e JOIN sessions s ON s.id = "
                             "e.session_id JOIN subjects su ON su.id = s.subject_id WHERE "
                             "su.code = 'S02'")
                        .value(0)
                        .toInt() > 0) {
                    ::kill(static_cast<pid_t>(p.processId()), SIGTERM);
                    sent = true;
                    break;
                }
            }
            p.waitForFinished(60000);
            if (!sent || p.exitCode() == 0) {
                qInfo("try %d: the run ended before the signal; again", attempt);
                continue;
            }
            QCOMPARE(p.exitCode(), 6);
            // Subjects not yet run have their plans and orders already.
            QCOMPARE(rows(db, "SELECT key, value FROM meta WHERE key LIKE 'subject_order:%' "
                              "ORDER BY key"),
                     (QStringList{"subject_order:S01|HA-HH", "subject_order:S02|HH-HA",
                                  "subject_order:S03|HA-HH", "subject_order:S04|HH-HA"}));
            const cotilt::testing::ProgramRun r = run({"--db", db, "--resume"});
            QVERIFY2(r.exitCode == 0, qPrintable(r.err));
            QStringList want;
            for (int k = 0; k < 4; ++k)
                want << expectedRow(k);
            // S02's interrupted session is resumed (one session each, all completed).
            QCOMPARE(ordersAndPlacements(db), want);
            QVERIFY2(r.out.contains(QRegularExpression(R"(\nHH-HA\s+2\s+\d)")), qPrintable(r.out));
            return;
        }
        QFAIL("4 tries, and every run ended before the signal");
    }

    void badDesignsAreRefusedBeforeAnythingIsWritten_data() {
        QTest::addColumn<QByteArray>("json");
        QTest::addColumn<QStringList>("extra");
        QTest::addColumn<int>("exitCode");
        QTest::addColumn<QString>("message");
        QTest::newRow("partner") << QByteArray(design(2)).replace("simulated-expert", "keyboard")
                                 << QStringList() << 3 << "humanHumanPartner: \"keyboard\"";
        // Names the design accepts, that a simulated run cannot play: refused, saying why.
        QTest::newRow("partner at the keys")
            << QByteArray(design(2)).replace("simulated-expert", "keyboard-ad") << QStringList()
            << 2 << "humanHumanPartner \"keyboard-ad\" needs a person at the GUI";
        QTest::newRow("partner's hand tray off the rig")
            << QByteArray(design(2)).replace("simulated-expert", "mocap-expert") << QStringList()
            << 2 << "humanHumanPartner \"mocap-expert\" needs the rig (--backend rig)";
        QTest::newRow("with --hh-partner")
            << design(2) << QStringList{"--hh-partner", "simulated-expert"} << 2
            << "--hh-partner with --design";
        QTest::newRow("protocol") << QByteArray(design(2)).replace("\"smoke\"", "\"exp9\"")
                                  << QStringList() << 3 << "protocol: exp9: no such protocol";
        QTest::newRow("pre/post counterbalanced")
            << QByteArray(design(2)).replace("\"smoke\"", "\"prepost.json\"") << QStringList() << 3
            << "order: \"counterbalanced\": protocol smoke is a pre/post design";
        QTest::newRow("with --protocol")
            << design(2) << QStringList{"--protocol", "exp1"} << 2 << "--protocol with --design";
        QTest::newRow("with --subjects")
            << design(2) << QStringList{"--subjects", "3"} << 2 << "--subjects with --design";
    }
    void badDesignsAreRefusedBeforeAnythingIsWritten() {
        QFETCH(QByteArray, json);
        QFETCH(QStringList, extra);
        QFETCH(int, exitCode);
        QFETCH(QString, message);
        QFile smoke(QStringLiteral(COTILT_RESOURCES_DIR "/protocols/smoke.json"));
        QVERIFY(smoke.open(QIODevice::ReadOnly));
        QByteArray prepost = smoke.readAll();
        prepost.replace("\"humanHumanTrials\": 2,",
                        "\"humanHumanTrials\": 2, \"humanHumanPlacement\": \"both\",");
        QVERIFY(prepost.contains("both"));
        writeFile(m_dir, "prepost.json", prepost);
        const QString file = writeFile(m_dir, "bad.json", json);
        const QString db = m_dir.filePath("bad.sqlite");
        const cotilt::testing::ProgramRun r =
            run(QStringList{"--design", file, "--db", db} + extra);
        QCOMPARE(r.exitCode, exitCode);
        QVERIFY2(r.err.contains(message), qPrintable(r.err));
        if (exitCode == 3)
            QVERIFY2(r.err.contains(file), qPrintable(r.err));
        QVERIFY(!QFile::exists(db));
    }
};

QTEST_GUILESS_MAIN(TestDesignRun)
#include "test_design_run.moc"
