// CSV export: RFC 4180 encoding that survives commas, quotes, line breaks and
// non-ASCII text, the documented columns of every file, values as stored,
// whole files only, and a clear error for a folder that cannot be written.

#include "cotilt/app/csv_export.h"
#include "cotilt/app/protocol.h"

#include <QDir>
#include <QFile>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

using namespace cotilt::app;

namespace {

QByteArray bytesOf(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return QByteArray();
    return f.readAll();
}

QVector<QStringList> readCsv(const QString& path) {
    return CsvExport::parse(bytesOf(path), path);
}

const QString kTricky = QStringLiteral("Zoë \"the fast\" Müller, 東京\r\nsecond line\nthird, ok");

} // namespace

class TestCsv : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void fieldsAreQuotedOnlyWhenNeeded();
    void trickyStringsRoundTrip();
    void parserRejectsBrokenQuoting();
    void everyFileHasItsDocumentedColumns();
    void valuesAreWrittenAsStored();
    void statisticsFiles();
    void onlySelectedSessionsAreExported();
    void unwritableFolderIsAnErrorNamingIt();

private:
    QTemporaryDir m_dir;
    std::unique_ptr<StudyDatabase> m_db;
    qint64 m_session = 0;
    qint64 m_otherSession = 0;
};

void TestCsv::initTestCase() {
    m_db = std::make_unique<StudyDatabase>(m_dir.filePath(QStringLiteral("study.sqlite")));
    SubjectRecord s;
    s.code = QStringLiteral("S01");
    s.age = 27;
    s.sex = QStringLiteral("f");
    s.handedness = QStringLiteral("left");
    s.notes = kTricky;
    s.created = QDateTime(QDate(2026, 12, 14), QTime(9, 30, 0, 125), Qt::UTC);
    const qint64 subject = m_db->addSubject(s).id;
    SubjectRecord archived;
    archived.code = QStringLiteral("S02");
    m_db->setSubjectArchived(m_db->addSubject(archived).id, true);

    SessionRecord session;
    session.subjectId = subject;
    session.protocolJson = QString::fromUtf8(
        loadProtocol(QStringLiteral("smoke"), QStringLiteral(COTILT_RESOURCES_DIR)).toJson());
    session.partner = QStringLiteral("intermediate");
    session.backend = QStringLiteral("sim");
    session.seed = 7;
    session.status = SessionStatus::Completed;
    session.lastCompletedBlock = 1;
    m_session = m_db->createSession(session).id;
    m_otherSession = m_db->createSession(session).id;

    RecordBatch batch;
    qint64 seq = 0;
    auto add = [&](int blockIndex, Phase phase, int score) {
        EpisodeRecord e;
        e.sessionId = m_session;
        e.seq = seq++;
        e.block = blockIndex;
        e.phase = phase;
        e.score = score;
        e.reached = score > 0;
        e.steps = score > 0 ? 201 - score : 200;
        e.episodeReturn = score > 0 ? 10.0 - e.steps : -200.0;
        e.status = EpisodeStatus::Completed;
        e.partner = QStringLiteral("intermediate");
        e.agentMode = QStringLiteral("mean");
        batch.episodesFinished << e;
    };
    add(0, Phase::Test, 0);
    add(0, Phase::Test, 30);
    add(1, Phase::Train, 150);
    add(1, Phase::Test, 180);
    add(1, Phase::Test, 190);
    add(1, Phase::HumanHuman, 195);
    add(1, Phase::HumanHuman, 185);
    TransitionRecord t;
    t.sessionId = m_session;
    t.episodeSeq = 2;
    t.t = 0;
    t.state = {0.1f, -0.2f, 0.003f, -0.004f, 0.05f, -0.06f};
    t.agentAction = -0.75f;
    t.humanCommand = 0.99f;
    t.reward = -1.f;
    t.nextState = {0.11f, -0.21f, 0.f, 0.f, 0.f, 0.f};
    batch.transitions << t;
    UpdateRecord u;
    u.sessionId = m_session;
    u.block = 1;
    u.updateIndex = 300;
    u.criticLoss = 0.25f;
    u.actorLoss = -1.5f;
    u.alpha = 0.05f;
    u.entropy = -0.9f;
    batch.updates << u;
    EventRecord ev;
    ev.sessionId = m_session;
    ev.time = QDateTime(QDate(2026, 12, 14), QTime(10, 0), Qt::UTC);
    ev.type = QStringLiteral("pause");
    ev.detail = QStringLiteral("experimenter: \"check the cable\"");
    batch.events << ev;
    m_db->writeBatch(batch);
}

void TestCsv::fieldsAreQuotedOnlyWhenNeeded() {
    QCOMPARE(CsvExport::encodeField(QStringLiteral("plain")), QByteArray("plain"));
    QCOMPARE(CsvExport::encodeField(QStringLiteral("a,b")), QByteArray("\"a,b\""));
    QCOMPARE(CsvExport::encodeField(QStringLiteral("say \"hi\"")),
             QByteArray("\"say \"\"hi\"\"\""));
    QCOMPARE(CsvExport::encodeField(QStringLiteral("two\nlines")), QByteArray("\"two\nlines\""));
    QCOMPARE(CsvExport::encodeField(QStringLiteral("cr\r")), QByteArray("\"cr\r\""));
    QCOMPARE(CsvExport::encodeField(QStringLiteral("Müller")), QByteArray("M\xc3\xbcller"));
    QCOMPARE(CsvExport::encodeRow({QStringLiteral("a"), QString(), QStringLiteral("c,d")}),
             QByteArray("a,,\"c,d\"\r\n"));
}

void TestCsv::trickyStringsRoundTrip() {
    const QStringList row = {kTricky,
                             QString(),
                             QStringLiteral("\""),
                             QStringLiteral(","),
                             QStringLiteral("\r\n"),
                             QStringLiteral("  spaced  ")};
    const QByteArray csv = CsvExport::encodeRow({QStringLiteral("h1"), QStringLiteral("h2")}) +
                           CsvExport::encodeRow(row) + CsvExport::encodeRow(row);
    const auto rows = CsvExport::parse(csv, QStringLiteral("mem"));
    QCOMPARE(rows.size(), 3);
    QCOMPARE(rows[1], row);
    QCOMPARE(rows[2], row);
    // A last line without a line end, and LF-only files from other tools.
    QCOMPARE(CsvExport::parse("a,b\nc,\"d\"", QStringLiteral("mem")),
             (QVector<QStringList>{{"a", "b"}, {"c", "d"}}));
}

void TestCsv::parserRejectsBrokenQuoting() {
    QVERIFY_THROWS_EXCEPTION(CsvError, CsvExport::parse("a,\"open\r\nb,c\r\n", "x.csv"));
    try {
        CsvExport::parse("h\r\nab\"c\r\n", QStringLiteral("x.csv"));
        QFAIL("a stray quote parsed");
    } catch (const CsvError& e) {
        QCOMPARE(QString::fromUtf8(e.what()),
                 QStringLiteral("x.csv: line 2: a quote inside a field that does not start with "
                                "a quote"));
    }
    QVERIFY_THROWS_EXCEPTION(CsvError, CsvExport::parse("\"a\"b\r\n", "x.csv"));
}

void TestCsv::everyFileHasItsDocumentedColumns() {
    const QString out = m_dir.filePath(QStringLiteral("export"));
    const QStringList written = CsvExport(*m_db).exportAll(out);
    QCOMPARE(written.size(), CsvExport::fileNames().size());
    // Nothing but the finished files: no temporary leftovers.
    QCOMPARE(QDir(out).entryList(QDir::Files, QDir::Name),
             QStringList({"comparison.csv", "episodes.csv", "events.csv", "group_curve.csv",
                          "group_tests.csv", "learning_curve.csv", "sessions.csv", "subjects.csv",
                          "transitions.csv", "updates.csv"}));
    const std::map<QString, QStringList> headers = {
        {"subjects.csv",
         {"subject_id", "code", "age", "sex", "handedness", "notes", "created", "archived"}},
        {"sessions.csv", {"session",     "subject",       "subject_id",  "protocol",
                          "partner",     "backend",       "preset",      "seed",
                          "started",     "ended",         "status",      "last_completed_block",
                          "attempt",     "protocol_json", "layout_json", "hh_partner",
                          "init_source", "init_session",  "init_block",  "init_sha256",
                          "init_replay"}},
        {"episodes.csv",
         {"session", "subject", "attempt", "seq", "block", "phase", "index", "steps", "reached",
          "score", "return", "status", "partner", "agent_mode", "interrupted", "x_partner"}},
        {"transitions.csv",
         {"session",      "attempt",       "episode_seq", "block",  "phase",      "t",
          "s_x",          "s_y",           "s_vx",        "s_vy",   "s_tilt_x",   "s_tilt_y",
          "agent_action", "human_command", "reward",      "next_x", "next_y",     "next_vx",
          "next_vy",      "next_tilt_x",   "next_tilt_y", "done",   "interrupted"}},
        {"updates.csv",
         {"session", "attempt", "block", "update_index", "critic_loss", "actor_loss", "alpha",
          "entropy", "interrupted"}},
        {"events.csv", {"session", "attempt", "time", "type", "detail", "episode_seq"}},
        {"learning_curve.csv",
         {"subject", "session", "block", "interaction_steps", "n", "test_mean", "test_std",
          "test_sem"}},
        {"comparison.csv",
         {"subject", "session", "condition", "n", "mean", "sem", "t", "df", "p",
          "first_block_goals", "order", "x_partner"}},
        {"group_curve.csv",
         {"protocol", "series", "block", "interaction_steps", "subjects", "mean", "sd", "sem",
          "ci_low", "ci_high"}},
        {"group_tests.csv",
         {"protocol", "subject", "test", "n", "estimate", "statistic", "df", "p", "ci_low",
          "ci_high", "note"}},
    };
    for (const auto& [name, columns] : headers) {
        const QByteArray bytes = bytesOf(QDir(out).filePath(name));
        QVERIFY2(bytes.endsWith("\r\n"), qPrintable(name));
        const auto rows = CsvExport::parse(bytes, name);
        QVERIFY2(!rows.isEmpty(), qPrintable(name));
        QCOMPARE(rows[0], columns);
        for (const QStringList& row : rows)
            QCOMPARE(row.size(), columns.size());
    }
}

void TestCsv::valuesAreWrittenAsStored() {
    const QString out = m_dir.filePath(QStringLiteral("values"));
    CsvExport(*m_db).exportAll(out);
    const auto subjects = readCsv(QDir(out).filePath(QStringLiteral("subjects.csv")));
    QCOMPARE(subjects.size(), 3); // archived subjects are exported, flagged
    QCOMPARE(subjects[1][1], QStringLiteral("S01"));
    QCOMPARE(subjects[1][5], kTricky);
    QCOMPARE(subjects[1][6], QStringLiteral("2026-12-14T09:30:00.125Z"));
    QCOMPARE(subjects[2][7], QStringLiteral("1"));

    const auto transitions = readCsv(QDir(out).filePath(QStringLiteral("transitions.csv")));
    QCOMPARE(transitions.size(), 2);
    const QStringList& t = transitions[1];
    QCOMPARE(t[3], QStringLiteral("1"));     // block, from the episode
    QCOMPARE(t[4], QStringLiteral("train")); // phase
    QCOMPARE(t.mid(6, 6), QStringList({"0.1", "-0.2", "0.003", "-0.004", "0.05", "-0.06"}));
    QCOMPARE(t.mid(12, 3), QStringList({"-0.75", "0.99", "-1"}));
    QCOMPARE(t[15], QStringLiteral("0.11"));

    const auto updates = readCsv(QDir(out).filePath(QStringLiteral("updates.csv")));
    QCOMPARE(updates[1], QStringList({QString::number(m_session), "0", "1", "300", "0.25", "-1.5",
                                      "0.05", "-0.9", "0"}));
    const auto events = readCsv(QDir(out).filePath(QStringLiteral("events.csv")));
    QCOMPARE(events[1][4], QStringLiteral("experimenter: \"check the cable\""));
    QCOMPARE(events[1][5], QString()); // not tied to an episode

    const auto episodes = readCsv(QDir(out).filePath(QStringLiteral("episodes.csv")));
    QCOMPARE(episodes.size(), 8);
    QCOMPARE(episodes[4][5], QStringLiteral("test"));
    QCOMPARE(episodes[4][9], QStringLiteral("180"));
    QCOMPARE(episodes[4][10], QStringLiteral("-11")); // return: 10 - 21 steps
    const auto sessions = readCsv(QDir(out).filePath(QStringLiteral("sessions.csv")));
    QCOMPARE(sessions[1][3], QStringLiteral("smoke"));
    QCOMPARE(parseProtocol(sessions[1][13].toUtf8(), "sessions.csv").totalInteractionSteps(), 50);

    // A second export replaces the files whole.
    CsvExport(*m_db).exportAll(out);
    QCOMPARE(readCsv(QDir(out).filePath(QStringLiteral("subjects.csv"))), subjects);
}

void TestCsv::statisticsFiles() {
    const QString out = m_dir.filePath(QStringLiteral("stats"));
    CsvExport(*m_db).exportAll(out);
    const auto curve = readCsv(QDir(out).filePath(QStringLiteral("learning_curve.csv")));
    QCOMPARE(curve.size(), 3);
    QCOMPARE(curve[1], QStringList({"S01", QString::number(m_session), "0", "0", "2", "15",
                                    "21.213203435596427", "15"}));
    QCOMPARE(curve[2].mid(0, 6),
             QStringList({"S01", QString::number(m_session), "1", "50", "2", "185"}));
    const auto comparison = readCsv(QDir(out).filePath(QStringLiteral("comparison.csv")));
    QCOMPARE(comparison.size(), 3); // the session without episodes has no rows
    // human-agent 180, 190 vs human-human 195, 185: each SEM 5, t = -5 / sqrt(50),
    // df = 2, p = 1 - |t| / sqrt(df + t^2) = 1 - 1 / sqrt(5) (Student's t with 2 df).
    QStringList row = comparison[1];
    const double p = row.takeAt(8).toDouble();
    const double t = row.takeAt(6).toDouble();
    QVERIFY2(std::fabs(t + 5.0 / std::sqrt(50.0)) < 1e-12, qPrintable(comparison[1][6]));
    QVERIFY2(std::fabs(p - (1.0 - 1.0 / std::sqrt(5.0))) < 1e-12, qPrintable(comparison[1][8]));
    // Then the subject's order, here the smoke protocol's own (no design), and
    // who held the agent's axis: the agent, and the session's human-human partner.
    QCOMPARE(row, QStringList({"S01", QString::number(m_session), "human-agent", "2", "185", "5",
                               "2", "1", "HA-HH", "agent"}));
    QCOMPARE(comparison[2].mid(2, 4), QStringList({"human-human", "2", "190", "5"}));
    QCOMPARE(comparison[2].mid(10), QStringList({"HA-HH", "simulated-expert"}));
}

void TestCsv::onlySelectedSessionsAreExported() {
    const QString out = m_dir.filePath(QStringLiteral("selected"));
    CsvExportOptions options;
    options.sessionIds = {m_otherSession};
    options.transitions = false;
    const QStringList written = CsvExport(*m_db).exportAll(out, options);
    QVERIFY(!QFile::exists(QDir(out).filePath(QStringLiteral("transitions.csv"))));
    QCOMPARE(written.size(), CsvExport::fileNames().size() - 1);
    QCOMPARE(readCsv(QDir(out).filePath(QStringLiteral("episodes.csv"))).size(), 1); // header only
    const auto sessions = readCsv(QDir(out).filePath(QStringLiteral("sessions.csv")));
    QCOMPARE(sessions.size(), 2);
    QCOMPARE(sessions[1][0], QString::number(m_otherSession));
}

void TestCsv::unwritableFolderIsAnErrorNamingIt() {
    const QString file = m_dir.filePath(QStringLiteral("a-file"));
    {
        QFile f(file);
        QVERIFY(f.open(QIODevice::WriteOnly));
    }
    const QString under = file + QStringLiteral("/csv");
    try {
        CsvExport(*m_db).exportAll(under);
        QFAIL("exported under a file");
    } catch (const CsvError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).startsWith(under + QStringLiteral(": cannot create")),
                 e.what());
    }
    try {
        CsvExport(*m_db).exportAll(file);
        QFAIL("exported into a file");
    } catch (const CsvError& e) {
        QCOMPARE(QString::fromUtf8(e.what()),
                 file + QStringLiteral(": is a file, not a folder for the CSV files"));
    }
    const QString sysPath = QStringLiteral("/sys/cotilt-subjects.csv");
    try {
        CsvExport(*m_db).exportSubjects(sysPath);
        QFAIL("exported into /sys");
    } catch (const CsvError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).startsWith(sysPath + QStringLiteral(": cannot write")),
                 e.what());
    }
}

QTEST_GUILESS_MAIN(TestCsv)
#include "test_csv.moc"
