// The study database: created and reopened with its schema, subjects that are
// archived and never deleted, codes that stay unique, files this build must
// not touch left byte for byte as they were, old files migrated, and the
// resume bookkeeping that marks rows instead of deleting them.

#include "cotilt/app/schema.h"
#include "cotilt/app/study_database.h"

#include <QFile>
#include <QSqlDatabase>
#include <QSqlQuery>
#include <QTemporaryDir>
#include <QtTest>

#include <atomic>
#include <mutex>
#include <thread>

using namespace cotilt::app;

namespace {

qint64 count(const StudyDatabase& db, const QString& table, const QString& where = QString()) {
    QSqlQuery q(db.connection());
    const QString sql = QStringLiteral("SELECT count(*) FROM %1 %2").arg(table, where);
    if (!q.exec(sql) || !q.next())
        qFatal("count failed: %s", qPrintable(sql));
    return q.value(0).toLongLong();
}

QString errorOpening(const QString& path) {
    try {
        StudyDatabase db(path);
    } catch (const StorageError& e) {
        return QString::fromUtf8(e.what());
    }
    return QString();
}

QByteArray bytesOf(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return QByteArray();
    return f.readAll();
}

// Runs `sql` on a raw connection of its own (as another program would).
void rawExec(const QString& path, const QStringList& statements) {
    const QString name = QStringLiteral("raw-%1").arg(quintptr(&statements));
    {
        QSqlDatabase db = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), name);
        db.setDatabaseName(path);
        QVERIFY(db.open());
        for (const QString& sql : statements) {
            QSqlQuery q(db);
            QVERIFY2(q.exec(sql), qPrintable(sql));
        }
        db.close();
    }
    QSqlDatabase::removeDatabase(name);
}

EpisodeRecord episode(qint64 session, int attempt, qint64 seq, int block, Phase phase, int score,
                      EpisodeStatus status = EpisodeStatus::Completed) {
    EpisodeRecord e;
    e.sessionId = session;
    e.attempt = attempt;
    e.seq = seq;
    e.block = block;
    e.phase = phase;
    e.index = int(seq);
    e.steps = score > 0 ? 201 - score : 200;
    e.reached = score > 0;
    e.score = score;
    e.episodeReturn = score > 0 ? -double(e.steps) + 10.0 : -200.0;
    e.status = status;
    e.partner = QStringLiteral("intermediate");
    e.agentMode = QStringLiteral("mean");
    return e;
}

} // namespace

class TestStorage : public QObject {
    Q_OBJECT
private slots:
    void createsAndReopensWithTheCurrentSchema();
    void subjectCodesAreUniqueAndSubjectsAreArchivedNotDeleted();
    void sessionsAreStoredAndFoundForResume();
    void newerSchemaIsRefusedAndTheFileIsUntouched();
    void newerSchemaInWalModeLeavesNoLogBeside();
    void connectionsOpenedTogetherShareTheFileSafely();
    void unwritablePathIsAnErrorAndCreatesNothing();
    void aFileThatIsNotADatabaseIsRefusedUntouched();
    void olderSchemaIsMigratedKeepingItsRows();
    void batchesAreIdempotent();
    void resumeMarksRowsInterruptedAndDeletesNothing();
    void queriesFilterByPhaseAndBlock();

private:
    QTemporaryDir m_dir;
    SubjectRecord addSubject(StudyDatabase& db, const QString& code);
    SessionRecord addSession(StudyDatabase& db, qint64 subjectId);
};

SubjectRecord TestStorage::addSubject(StudyDatabase& db, const QString& code) {
    SubjectRecord s;
    s.code = code;
    s.age = 31;
    s.sex = QStringLiteral("f");
    s.handedness = QStringLiteral("right");
    s.notes = QStringLiteral("wears glasses, \"prefers\" the left chair");
    return db.addSubject(s);
}

SessionRecord TestStorage::addSession(StudyDatabase& db, qint64 subjectId) {
    SessionRecord s;
    s.subjectId = subjectId;
    s.protocolJson = QStringLiteral(R"({"name": "smoke"})");
    s.partner = QStringLiteral("intermediate");
    s.backend = QStringLiteral("sim");
    s.preset = QStringLiteral("paper");
    s.seed = 18446744073709551615ULL; // the largest seed survives SQLite's signed integers
    s.started = QDateTime::currentDateTimeUtc();
    s.status = SessionStatus::Running;
    return db.createSession(s);
}

void TestStorage::createsAndReopensWithTheCurrentSchema() {
    const QString path = m_dir.filePath(QStringLiteral("new/sub/study.sqlite"));
    qint64 id = 0;
    {
        StudyDatabase db = StudyDatabase::open(path);
        QCOMPARE(db.schemaVersion(), StudyDatabase::currentSchemaVersion());
        QCOMPARE(db.schemaVersion(), latestSchemaVersion());
        QSqlQuery q(db.connection());
        QVERIFY(q.exec(QStringLiteral("PRAGMA journal_mode")) && q.next());
        QCOMPARE(q.value(0).toString(), QStringLiteral("wal"));
        QVERIFY(q.exec(QStringLiteral("PRAGMA foreign_keys")) && q.next());
        QCOMPARE(q.value(0).toInt(), 1);
        QVERIFY(q.exec(QStringLiteral("SELECT value FROM meta WHERE key = 'app_version'")) &&
                q.next());
        QVERIFY(!q.value(0).toString().isEmpty());
        id = addSubject(db, QStringLiteral("S01")).id;
    }
    StudyDatabase again(path);
    QCOMPARE(again.schemaVersion(), StudyDatabase::currentSchemaVersion());
    const auto s = again.subject(id);
    QVERIFY(s.has_value());
    QCOMPARE(s->code, QStringLiteral("S01"));
    QCOMPARE(s->notes, QStringLiteral("wears glasses, \"prefers\" the left chair"));
    QVERIFY(s->created.isValid());
    // Two connections to one file in one thread are independent.
    StudyDatabase third(path);
    QVERIFY(third.connectionName() != again.connectionName());
    QCOMPARE(third.subjects().size(), 1);
}

void TestStorage::subjectCodesAreUniqueAndSubjectsAreArchivedNotDeleted() {
    StudyDatabase db(m_dir.filePath(QStringLiteral("subjects.sqlite")));
    const SubjectRecord s1 = addSubject(db, QStringLiteral("S01"));
    const SubjectRecord s2 = addSubject(db, QStringLiteral("S02"));
    QVERIFY(s1.id > 0 && s2.id > 0 && s1.id != s2.id);

    for (const QString& code :
         {QStringLiteral("S01"), QStringLiteral("s01"), QStringLiteral(" S01 ")}) {
        try {
            addSubject(db, code);
            QFAIL(qPrintable(QStringLiteral("duplicate code '%1' accepted").arg(code)));
        } catch (const StorageError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).endsWith(QStringLiteral("already exists")),
                     e.what());
            QVERIFY2(QString::fromUtf8(e.what()).contains(QStringLiteral("subject code '")),
                     e.what());
        }
    }
    try {
        addSubject(db, QStringLiteral("S01"));
    } catch (const StorageError& e) {
        QCOMPARE(QString::fromUtf8(e.what()),
                 db.path() + QStringLiteral(": subject code 'S01' already exists"));
    }
    QCOMPARE(count(db, QStringLiteral("subjects")), 2);

    // Renaming onto another subject's code is refused too.
    SubjectRecord renamed = s2;
    renamed.code = QStringLiteral("S01");
    QVERIFY_THROWS_EXCEPTION(StorageError, db.updateSubject(renamed));
    renamed.code = QStringLiteral("S02b");
    renamed.age = 40;
    db.updateSubject(renamed);
    QCOMPARE(db.subject(s2.id)->code, QStringLiteral("S02b"));
    QCOMPARE(db.subject(s2.id)->age, 40);

    db.setSubjectArchived(s1.id, true);
    QCOMPARE(db.subjects().size(), 1);
    QCOMPARE(db.subjects().front().code, QStringLiteral("S02b"));
    QCOMPARE(db.subjects(true).size(), 2);
    QVERIFY(db.subject(s1.id)->archived);
    QCOMPARE(count(db, QStringLiteral("subjects")), 2); // archived, not deleted
    // An archived subject's code stays taken: its data still carries it.
    QVERIFY_THROWS_EXCEPTION(StorageError, addSubject(db, QStringLiteral("S01")));
    db.setSubjectArchived(s1.id, false);
    QCOMPARE(db.subjects().size(), 2);
    QVERIFY_THROWS_EXCEPTION(StorageError, db.setSubjectArchived(9999, true));
}

void TestStorage::sessionsAreStoredAndFoundForResume() {
    StudyDatabase db(m_dir.filePath(QStringLiteral("sessions.sqlite")));
    const SubjectRecord subject = addSubject(db, QStringLiteral("S01"));
    const SubjectRecord other = addSubject(db, QStringLiteral("S02"));
    SessionRecord a = addSession(db, subject.id);
    SessionRecord b = addSession(db, subject.id);
    SessionRecord c = addSession(db, other.id);
    const auto stored = db.session(a.id);
    QVERIFY(stored.has_value());
    QCOMPARE(stored->seed, 18446744073709551615ULL);
    QCOMPARE(stored->protocolJson, a.protocolJson);
    QCOMPARE(stored->status, SessionStatus::Running);
    QCOMPARE(stored->lastCompletedBlock, -1);
    QCOMPARE(stored->started.toMSecsSinceEpoch(), a.started.toMSecsSinceEpoch());

    QCOMPARE(db.sessionsForSubject(subject.id).size(), 2);
    QCOMPARE(db.sessionsForSubject(other.id).size(), 1);

    b.status = SessionStatus::Completed;
    b.ended = QDateTime::currentDateTimeUtc();
    b.lastCompletedBlock = 1;
    db.updateSession(b);
    db.setSessionStatus(c.id, SessionStatus::Paused);
    db.setLastCompletedBlock(a.id, 3);
    QCOMPARE(db.session(a.id)->lastCompletedBlock, 3);
    QCOMPARE(db.session(b.id)->status, SessionStatus::Completed);
    QVERIFY(db.session(b.id)->ended.isValid());

    QVector<qint64> resumable;
    for (const SessionRecord& s : db.findInterruptedSessions())
        resumable << s.id;
    QCOMPARE(resumable, (QVector<qint64>{a.id, c.id}));

    SessionRecord orphan;
    orphan.subjectId = 4242;
    QVERIFY_THROWS_EXCEPTION(StorageError, db.createSession(orphan));
}

void TestStorage::newerSchemaIsRefusedAndTheFileIsUntouched() {
    const QString path = m_dir.filePath(QStringLiteral("future.sqlite"));
    {
        StudyDatabase db(path);
        addSubject(db, QStringLiteral("S01"));
    }
    const int future = StudyDatabase::currentSchemaVersion() + 1;
    // Another (newer) cotilt wrote this file, and left it in rollback-journal
    // mode, so its bytes are all in the main file.
    rawExec(
        path,
        {QStringLiteral("PRAGMA journal_mode = DELETE"),
         QStringLiteral("UPDATE meta SET value = '%1' WHERE key = 'schema_version'").arg(future)});
    QVERIFY(!QFile::exists(path + QStringLiteral("-wal")));
    const QByteArray before = bytesOf(path);
    QVERIFY(!before.isEmpty());

    const QString error = errorOpening(path);
    QCOMPARE(error, QStringLiteral("%1: the file's schema version %2 is newer than this cotilt "
                                   "supports (%3); open it with a newer cotilt. The file was not "
                                   "changed.")
                        .arg(path)
                        .arg(future)
                        .arg(StudyDatabase::currentSchemaVersion()));
    QCOMPARE(bytesOf(path), before);
    QVERIFY(!QFile::exists(path + QStringLiteral("-wal")));
}

void TestStorage::newerSchemaInWalModeLeavesNoLogBeside() {
    // The newer cotilt left its file in WAL mode (as this one does): reading
    // its version makes SQLite create an empty log and an index beside it,
    // which the refusal must not leave behind.
    QTemporaryDir dir;
    const QString path = dir.filePath(QStringLiteral("future-wal.sqlite"));
    {
        StudyDatabase db(path);
        addSubject(db, QStringLiteral("S01"));
    }
    const int future = StudyDatabase::currentSchemaVersion() + 1;
    rawExec(
        path,
        {QStringLiteral("UPDATE meta SET value = '%1' WHERE key = 'schema_version'").arg(future)});
    QCOMPARE(QDir(dir.path()).entryList(QDir::Files), QStringList{"future-wal.sqlite"});
    const QByteArray before = bytesOf(path);

    const QString error = errorOpening(path);
    QVERIFY2(error.contains(QStringLiteral("is newer than this cotilt")), qPrintable(error));
    QCOMPARE(bytesOf(path), before);
    QCOMPARE(QDir(dir.path()).entryList(QDir::Files), QStringList{"future-wal.sqlite"});
}

void TestStorage::connectionsOpenedTogetherShareTheFileSafely() {
    // The GUI, the recorder and a second session each open their own
    // connection, at moments nobody coordinates: opening (and its version
    // probe) must never disturb a connection already using the file.
    QTemporaryDir dir;
    const QString path = dir.filePath(QStringLiteral("shared.sqlite"));
    { StudyDatabase create(path); }
    constexpr int kThreads = 2, kOpens = 400;
    std::atomic<int> failures{0};
    QString firstFailure;
    std::mutex failureMutex;
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
        threads.emplace_back([&, t] {
            for (int i = 0; i < kOpens; ++i) {
                try {
                    StudyDatabase db(path);
                    SubjectRecord s;
                    s.code = QStringLiteral("T%1-%2").arg(t).arg(i);
                    db.addSubject(s);
                } catch (const std::exception& e) {
                    if (failures.fetch_add(1) == 0) {
                        std::lock_guard lock(failureMutex);
                        firstFailure = QString::fromUtf8(e.what());
                    }
                }
            }
        });
    }
    for (auto& th : threads)
        th.join();
    QVERIFY2(failures.load() == 0, qPrintable(firstFailure));
    StudyDatabase db(path);
    QCOMPARE(int(db.subjects(true).size()), kThreads * kOpens);
    QSqlQuery check(db.connection());
    QVERIFY(check.exec(QStringLiteral("PRAGMA integrity_check")));
    QVERIFY(check.next());
    QCOMPARE(check.value(0).toString(), QStringLiteral("ok"));
}

void TestStorage::unwritablePathIsAnErrorAndCreatesNothing() {
    // A folder that cannot be created: its parent is a regular file.
    const QString file = m_dir.filePath(QStringLiteral("plain-file"));
    {
        QFile f(file);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("x");
    }
    const QString underFile = file + QStringLiteral("/study.sqlite");
    QCOMPARE(errorOpening(underFile), underFile +
                                          QStringLiteral(": cannot create the study database: ") +
                                          file + QStringLiteral(" is not a folder"));
    QCOMPARE(bytesOf(file), QByteArray("x"));

    // A folder where nobody may create files (not even root).
    const QString inProc = QStringLiteral("/proc/cotilt-study/study.sqlite");
    const QString error = errorOpening(inProc);
    QVERIFY2(error.startsWith(inProc + QStringLiteral(": cannot create")), qPrintable(error));
    QVERIFY(!QFile::exists(QStringLiteral("/proc/cotilt-study")));

    // A folder that exists but refuses new files (sysfs refuses even root).
    QCOMPARE(errorOpening(QStringLiteral("/sys/cotilt-study.sqlite")),
             QStringLiteral("/sys/cotilt-study.sqlite: cannot create the study database: "
                            "Permission denied"));
    QCOMPARE(errorOpening(QStringLiteral("/dev/null")),
             QStringLiteral("/dev/null: is not a regular file (a device or a socket?)"));

    // A folder given where a file is expected.
    QCOMPARE(errorOpening(m_dir.path()),
             m_dir.path() + QStringLiteral(": is a folder, not a study database file"));
    QCOMPARE(errorOpening(QString()), QStringLiteral("study database: no file name given"));
}

void TestStorage::aFileThatIsNotADatabaseIsRefusedUntouched() {
    const QString path = m_dir.filePath(QStringLiteral("notes.txt"));
    {
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("subject,score\nS01,190\n");
    }
    const QByteArray before = bytesOf(path);
    QCOMPARE(errorOpening(path),
             path + QStringLiteral(": not an SQLite database (a study file starts with "
                                   "\"SQLite format 3\"); choose another file"));
    QCOMPARE(bytesOf(path), before);

    // An SQLite file of some other program.
    const QString other = m_dir.filePath(QStringLiteral("other.sqlite"));
    rawExec(other, {QStringLiteral("PRAGMA journal_mode = DELETE"),
                    QStringLiteral("CREATE TABLE contacts (name TEXT)")});
    const QByteArray otherBefore = bytesOf(other);
    QVERIFY(errorOpening(other).contains(QStringLiteral("not a cotilt study database")));
    QCOMPARE(bytesOf(other), otherBefore);
}

void TestStorage::olderSchemaIsMigratedKeepingItsRows() {
    const QString path = m_dir.filePath(QStringLiteral("v1.sqlite"));
    const QString name = QStringLiteral("make-v1");
    {
        QSqlDatabase raw = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), name);
        raw.setDatabaseName(path);
        QVERIFY(raw.open());
        migrateSchema(raw, path, 0, 1); // a file as the first schema left it
        QCOMPARE(readSchemaVersion(raw, path), 1);
        QSqlQuery q(raw);
        QVERIFY(q.exec(QStringLiteral("INSERT INTO subjects (code, created) VALUES ('S07', "
                                      "'2026-01-02T03:04:05.000Z')")));
        QVERIFY(q.exec(QStringLiteral("INSERT INTO sessions (subject_id, protocol_json, status) "
                                      "VALUES (1, '{}', 'running')")));
        QVERIFY(q.exec(QStringLiteral(
            "INSERT INTO episodes (session_id, attempt, seq, block, phase, idx, steps, reached, "
            "score, episode_return, status) VALUES (1, 0, 0, 0, 'test', 0, 30, 1, 171, -20, "
            "'completed')")));
        // v1 has no checkpoints table yet.
        QVERIFY(!q.exec(QStringLiteral("SELECT count(*) FROM checkpoints")));
        raw.close();
    }
    QSqlDatabase::removeDatabase(name);

    StudyDatabase db(path);
    QCOMPARE(db.schemaVersion(), StudyDatabase::currentSchemaVersion());
    QCOMPARE(db.subjectByCode(QStringLiteral("S07"))->created,
             QDateTime(QDate(2026, 1, 2), QTime(3, 4, 5), Qt::UTC));
    const auto session = db.session(1);
    QVERIFY(session.has_value());
    QCOMPARE(session->lastCompletedBlock, -1); // the new columns' defaults
    QCOMPARE(session->attempt, 0);
    const auto episodes = db.episodes(1);
    QCOMPARE(episodes.size(), 1);
    QCOMPARE(episodes[0].score, 171);
    QVERIFY(!episodes[0].interrupted);
    RecordBatch batch;
    CheckpointRecord c;
    c.sessionId = 1;
    c.block = 0;
    c.path = QStringLiteral("/tmp/ckpt-0.bin");
    batch.checkpoints << c;
    db.writeBatch(batch);
    QCOMPARE(db.checkpoints(1).size(), 1);
}

void TestStorage::batchesAreIdempotent() {
    StudyDatabase db(m_dir.filePath(QStringLiteral("batches.sqlite")));
    const qint64 session = addSession(db, addSubject(db, QStringLiteral("S01")).id).id;
    RecordBatch batch;
    EpisodeRecord started = episode(session, 0, 0, 1, Phase::Train, 0, EpisodeStatus::Running);
    batch.episodesStarted << started;
    for (int t = 0; t < 5; ++t) {
        TransitionRecord tr;
        tr.sessionId = session;
        tr.episodeSeq = 0;
        tr.t = t;
        tr.state = {0.1f * t, -0.1f, 0.01f, 0.02f, 0.05f, -0.05f};
        tr.agentAction = 0.5f;
        tr.reward = -1.f;
        batch.transitions << tr;
    }
    for (int i = 1; i <= 3; ++i) {
        UpdateRecord u;
        u.sessionId = session;
        u.block = 1;
        u.updateIndex = i;
        u.criticLoss = 1.f / float(i);
        batch.updates << u;
    }
    EventRecord ev;
    ev.sessionId = session;
    ev.time = QDateTime(QDate(2026, 12, 14), QTime(12, 0), Qt::UTC);
    ev.type = QStringLiteral("pause");
    batch.events << ev;
    db.writeBatch(batch);
    db.writeBatch(batch); // resent, e.g. after a commit whose result was not seen
    QCOMPARE(count(db, QStringLiteral("episodes")), 1);
    QCOMPARE(count(db, QStringLiteral("transitions")), 5);
    QCOMPARE(db.transitionCount(session), 5);
    QCOMPARE(count(db, QStringLiteral("updates")), 3);
    QCOMPARE(count(db, QStringLiteral("events")), 1);

    // Finishing overwrites the started row; a late resend of "started" does not undo it.
    RecordBatch finish;
    finish.episodesFinished << episode(session, 0, 0, 1, Phase::Train, 150);
    db.writeBatch(finish);
    RecordBatch late;
    late.episodesStarted << started;
    db.writeBatch(late);
    const auto stored = db.episodes(session);
    QCOMPARE(stored.size(), 1);
    QCOMPARE(stored[0].status, EpisodeStatus::Completed);
    QCOMPARE(stored[0].score, 150);
    QVERIFY(stored[0].reached);

    const auto transitions = db.transitions(session, 0, 0);
    QCOMPARE(transitions.size(), 5);
    QCOMPARE(transitions[3].state[0], 0.1f * 3);
    QCOMPARE(transitions[3].agentAction, 0.5f);

    // A batch that fails part way leaves nothing of itself behind.
    RecordBatch bad;
    bad.episodesFinished << episode(session, 0, 1, 1, Phase::Train, 0);
    SessionRecord missing;
    missing.id = 777;
    bad.sessionStates << missing;
    QVERIFY_THROWS_EXCEPTION(StorageError, db.writeBatch(bad));
    QCOMPARE(count(db, QStringLiteral("episodes")), 1);
}

void TestStorage::resumeMarksRowsInterruptedAndDeletesNothing() {
    StudyDatabase db(m_dir.filePath(QStringLiteral("resume.sqlite")));
    SessionRecord session = addSession(db, addSubject(db, QStringLiteral("S01")).id);
    const qint64 id = session.id;
    RecordBatch batch;
    qint64 seq = 0;
    for (int block = 0; block <= 2; ++block) {
        for (int i = 0; i < 2; ++i)
            batch.episodesFinished << episode(id, 0, seq++, block, Phase::Test, 100 + block);
        UpdateRecord u;
        u.sessionId = id;
        u.block = block;
        u.updateIndex = block + 1;
        batch.updates << u;
        CheckpointRecord c;
        c.sessionId = id;
        c.block = block;
        c.path = QStringLiteral("/tmp/ckpt-%1").arg(block);
        batch.checkpoints << c;
    }
    // The episode in flight when the process died.
    batch.episodesStarted << episode(id, 0, seq++, 2, Phase::Train, 0, EpisodeStatus::Running);
    session.lastCompletedBlock = 1; // block 2 never completed
    batch.sessionStates << session;
    db.writeBatch(batch);
    const qint64 episodesBefore = count(db, QStringLiteral("episodes"));

    const SessionRecord resumed = db.beginResume(id);
    QCOMPARE(resumed.attempt, 1);
    QCOMPARE(resumed.status, SessionStatus::Running);
    QCOMPARE(db.session(id)->attempt, 1);
    QCOMPARE(count(db, QStringLiteral("episodes")), episodesBefore); // nothing deleted
    QCOMPARE(count(db, QStringLiteral("episodes"), QStringLiteral("WHERE interrupted = 1")), 3);
    QCOMPARE(count(db, QStringLiteral("episodes"), QStringLiteral("WHERE status = 'running'")), 0);
    QCOMPARE(count(db, QStringLiteral("episodes"), QStringLiteral("WHERE status = 'aborted'")), 1);
    QCOMPARE(count(db, QStringLiteral("updates"), QStringLiteral("WHERE interrupted = 1")), 1);
    QCOMPARE(db.updates(id, false).size(), 2);
    QVERIFY(db.checkpointForBlock(id, 1).has_value());
    QVERIFY(!db.checkpointForBlock(id, 2).has_value()); // block 2 is run again
    bool resumeLogged = false;
    for (const EventRecord& e : db.events(id))
        resumeLogged |= e.type == QLatin1String("resume") && e.attempt == 1;
    QVERIFY(resumeLogged);

    // Scores skip the interrupted block until attempt 1 records it again.
    auto scores = db.scoresByBlock(id, Phase::Test);
    QCOMPARE(scores.size(), 2);
    QCOMPARE(scores[1].block, 1);
    RecordBatch rerun;
    rerun.episodesFinished << episode(id, 1, 0, 2, Phase::Test, 190);
    db.writeBatch(rerun);
    scores = db.scoresByBlock(id, Phase::Test);
    QCOMPARE(scores.size(), 3);
    QCOMPARE(scores[2].scores, QVector<int>{190});

    // Marking is idempotent: a second mark of the same attempt marks nothing new.
    QCOMPARE(db.markAttemptInterrupted(id, 0, 2), 0);
    SessionRecord done = *db.session(id);
    done.status = SessionStatus::Completed;
    db.updateSession(done);
    QVERIFY_THROWS_EXCEPTION(StorageError, db.beginResume(id));
}

void TestStorage::queriesFilterByPhaseAndBlock() {
    StudyDatabase db(m_dir.filePath(QStringLiteral("queries.sqlite")));
    const qint64 id = addSession(db, addSubject(db, QStringLiteral("S01")).id).id;
    RecordBatch batch;
    batch.episodesFinished << episode(id, 0, 0, 0, Phase::Test, 0)
                           << episode(id, 0, 1, 0, Phase::Test, 120)
                           << episode(id, 0, 2, 1, Phase::Train, 160)
                           << episode(id, 0, 3, 1, Phase::Train, 0)
                           << episode(id, 0, 4, 1, Phase::Test, 180)
                           << episode(id, 0, 5, 1, Phase::HumanHuman, 190)
                           << episode(id, 0, 6, 1, Phase::Test, 0, EpisodeStatus::Aborted);
    db.writeBatch(batch);
    EpisodeQuery tests;
    tests.phase = Phase::Test;
    QCOMPARE(db.episodes(id, tests).size(), 4);
    tests.block = 1;
    QCOMPARE(db.episodes(id, tests).size(), 2);
    tests.completedOnly = true;
    QCOMPARE(db.episodes(id, tests).size(), 1);
    const auto train = db.scoresByBlock(id, Phase::Train);
    QCOMPARE(train.size(), 1);
    QCOMPARE(train[0].reachedCount, 1);
    const auto test = db.scoresByBlock(id, Phase::Test);
    QCOMPARE(test.size(), 2);
    QCOMPARE(test[0].scores, (QVector<int>{0, 120}));
    QCOMPARE(test[1].scores, QVector<int>{180}); // the aborted episode is no score
    QCOMPARE(db.scoresByBlock(id, Phase::HumanHuman)[0].scores, QVector<int>{190});
}

QTEST_GUILESS_MAIN(TestStorage)
#include "test_storage.moc"
