#include "cotilt/app/study_database.h"

#include "cotilt/app/schema.h"

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QSqlDatabase>
#include <QSqlError>
#include <QSqlQuery>
#include <QUrl>
#include <QVariant>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>

#include <fcntl.h>
#include <unistd.h>

namespace cotilt::app {

namespace {

std::atomic<quint64> g_connectionCounter{0};

[[noreturn]] void fail(const QString& path, const QString& what) {
    throw StorageError((path + QStringLiteral(": ") + what).toStdString());
}

QString uniqueConnectionName() {
    return QStringLiteral("cotilt-study-%1").arg(g_connectionCounter.fetch_add(1));
}

QVariant timeValue(const QDateTime& time) {
    if (!time.isValid())
        return QVariant(); // NULL
    return time.toUTC().toString(Qt::ISODateWithMs);
}

QDateTime timeFrom(const QVariant& value) {
    if (value.isNull())
        return {};
    return QDateTime::fromString(value.toString(), Qt::ISODateWithMs);
}

// Checks, before SQLite touches anything, that `path` can be created or
// written, and creates its missing folders. Returns the first folder it
// created (empty if none), so a failed open can remove what it made.
QString prepareLocation(const QString& path) {
    const QFileInfo info(path);
    if (info.exists()) {
        if (info.isDir())
            fail(path, QStringLiteral("is a folder, not a study database file"));
        if (!info.isFile())
            fail(path, QStringLiteral("is not a regular file (a device or a socket?)"));
        if (::access(QFile::encodeName(path).constData(), R_OK | W_OK) != 0) {
            fail(path, QStringLiteral("cannot write the study database: %1")
                           .arg(QString::fromLocal8Bit(std::strerror(errno))));
        }
        return QString();
    }
    // Find the nearest existing ancestor: it must be a writable folder.
    std::filesystem::path dir =
        std::filesystem::path(QFile::encodeName(info.absolutePath()).constData());
    std::filesystem::path existing = dir;
    QString firstMissing;
    std::error_code ec;
    while (!std::filesystem::exists(existing, ec)) {
        firstMissing = QFile::decodeName(existing.c_str());
        if (!existing.has_parent_path() || existing.parent_path() == existing)
            break;
        existing = existing.parent_path();
    }
    if (!std::filesystem::is_directory(existing, ec)) {
        fail(path, QStringLiteral("cannot create the study database: %1 is not a folder")
                       .arg(QFile::decodeName(existing.c_str())));
    }
    if (::access(existing.c_str(), W_OK | X_OK) != 0) {
        fail(path, QStringLiteral("cannot create the study database: folder %1: %2")
                       .arg(QFile::decodeName(existing.c_str()),
                            QString::fromLocal8Bit(std::strerror(errno))));
    }
    if (!firstMissing.isEmpty()) {
        std::filesystem::create_directories(dir, ec);
        if (ec) {
            fail(path, QStringLiteral("cannot create the folder %1: %2")
                           .arg(QFile::decodeName(dir.c_str()),
                                QString::fromLocal8Bit(ec.message().c_str())));
        }
    }
    // Create the (empty) file here rather than in SQLite, whose error for a
    // refused create is only "unable to open database file".
    const int fd = ::open(QFile::encodeName(path).constData(), O_RDWR | O_CREAT | O_EXCL, 0644);
    if (fd < 0) {
        const QString reason = QString::fromLocal8Bit(std::strerror(errno));
        if (!firstMissing.isEmpty()) {
            std::filesystem::remove_all(QFile::encodeName(firstMissing).constData(), ec);
        }
        fail(path, QStringLiteral("cannot create the study database: %1").arg(reason));
    }
    ::close(fd);
    return firstMissing;
}

bool looksLikeSqlite(const QString& path) {
    QFile file(path);
    if (!file.open(QIODevice::ReadOnly))
        return false;
    const QByteArray head = file.read(16);
    return head.size() == 0 || head == QByteArray("SQLite format 3\0", 16);
}

// Reads the schema version through a read-only connection, so a file this
// build must refuse is never modified (not even switched to WAL). A plain
// reader of a WAL-mode file would create an empty write-ahead log and a
// shared-memory index beside it; when there is no log (no connection has the
// file open, and everything is in the main file) the probe opens it as
// immutable instead, which creates nothing. When a log exists, another
// connection may be using the file, so the probe reads through it like any
// reader (the log and index are that connection's, and are left alone).
int probeSchemaVersion(const QString& path) {
    const QString walPath = path + QStringLiteral("-wal");
    const bool hasLog = QFileInfo::exists(walPath) && QFileInfo(walPath).size() > 0;
    const QString name = uniqueConnectionName();
    int version = 0;
    {
        QSqlDatabase probe = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), name);
        if (hasLog) {
            probe.setDatabaseName(path);
            probe.setConnectOptions(
                QStringLiteral("QSQLITE_OPEN_READONLY;QSQLITE_BUSY_TIMEOUT=5000"));
        } else {
            probe.setDatabaseName(QUrl::fromLocalFile(QFileInfo(path).absoluteFilePath())
                                      .toString(QUrl::FullyEncoded) +
                                  QStringLiteral("?immutable=1"));
            probe.setConnectOptions(QStringLiteral("QSQLITE_OPEN_READONLY;QSQLITE_OPEN_URI"));
        }
        try {
            if (!probe.open())
                fail(path, QStringLiteral("cannot open: %1").arg(probe.lastError().text()));
            version = readSchemaVersion(probe, path);
        } catch (...) {
            probe.close();
            probe = QSqlDatabase();
            QSqlDatabase::removeDatabase(name);
            throw;
        }
        probe.close();
    }
    QSqlDatabase::removeDatabase(name);
    return version;
}

// PRAGMA quick_check over a read-only connection: the problems it lists
// (empty: none). A file that cannot even be opened is one problem.
QStringList quickCheck(const QString& path) {
    const QString name = uniqueConnectionName();
    QStringList problems;
    {
        QSqlDatabase db = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), name);
        // As probeSchemaVersion: without a write-ahead log the file is opened
        // immutable, so that checking it creates no -wal or -shm beside it.
        const QString walPath = path + QStringLiteral("-wal");
        if (QFileInfo::exists(walPath) && QFileInfo(walPath).size() > 0) {
            db.setDatabaseName(path);
            db.setConnectOptions(QStringLiteral("QSQLITE_OPEN_READONLY;QSQLITE_BUSY_TIMEOUT=5000"));
        } else {
            db.setDatabaseName(QUrl::fromLocalFile(QFileInfo(path).absoluteFilePath())
                                   .toString(QUrl::FullyEncoded) +
                               QStringLiteral("?immutable=1"));
            db.setConnectOptions(QStringLiteral("QSQLITE_OPEN_READONLY;QSQLITE_OPEN_URI"));
        }
        if (!db.open()) {
            problems << db.lastError().text();
        } else {
            QSqlQuery q(db);
            if (!q.exec(QStringLiteral("PRAGMA quick_check"))) {
                problems << q.lastError().text();
            } else {
                while (q.next()) {
                    const QString line = q.value(0).toString();
                    if (line != QLatin1String("ok"))
                        problems << line;
                }
                if (q.lastError().isValid())
                    problems << q.lastError().text();
            }
            q.finish();
            db.close();
        }
    }
    QSqlDatabase::removeDatabase(name);
    return problems;
}

SubjectRecord subjectFrom(const QSqlQuery& q) {
    SubjectRecord s;
    s.id = q.value(0).toLongLong();
    s.code = q.value(1).toString();
    s.age = q.value(2).toInt();
    s.sex = q.value(3).toString();
    s.handedness = q.value(4).toString();
    s.notes = q.value(5).toString();
    s.created = timeFrom(q.value(6));
    s.archived = q.value(7).toBool();
    return s;
}
const char* const kSubjectColumns = "id, code, age, sex, handedness, notes, created, archived";

SessionRecord sessionFrom(const QSqlQuery& q) {
    SessionRecord s;
    s.id = q.value(0).toLongLong();
    s.subjectId = q.value(1).toLongLong();
    s.protocolJson = q.value(2).toString();
    s.layoutJson = q.value(3).toString();
    s.partner = q.value(4).toString();
    s.backend = q.value(5).toString();
    s.preset = q.value(6).toString();
    s.seed = q.value(7).toString().toULongLong();
    s.started = timeFrom(q.value(8));
    s.ended = timeFrom(q.value(9));
    sessionStatusFromName(q.value(10).toString(), &s.status);
    s.lastCompletedBlock = q.value(11).toInt();
    s.attempt = q.value(12).toInt();
    return s;
}
const char* const kSessionColumns =
    "id, subject_id, protocol_json, layout_json, partner, backend, preset, seed, started, ended, "
    "status, last_completed_block, attempt";

EpisodeRecord episodeFrom(const QSqlQuery& q) {
    EpisodeRecord e;
    e.sessionId = q.value(0).toLongLong();
    e.attempt = q.value(1).toInt();
    e.seq = q.value(2).toLongLong();
    e.block = q.value(3).toInt();
    phaseFromName(q.value(4).toString(), &e.phase);
    e.index = q.value(5).toInt();
    e.steps = q.value(6).toInt();
    e.reached = q.value(7).toBool();
    e.score = q.value(8).toInt();
    e.episodeReturn = q.value(9).toDouble();
    episodeStatusFromName(q.value(10).toString(), &e.status);
    e.partner = q.value(11).toString();
    e.agentMode = q.value(12).toString();
    e.interrupted = q.value(13).toBool();
    return e;
}
const char* const kEpisodeColumns = "session_id, attempt, seq, block, phase, idx, steps, reached, "
                                    "score, episode_return, status, partner, "
                                    "agent_mode, interrupted";

CheckpointRecord checkpointFrom(const QSqlQuery& q) {
    CheckpointRecord c;
    c.sessionId = q.value(0).toLongLong();
    c.attempt = q.value(1).toInt();
    c.block = q.value(2).toInt();
    c.path = q.value(3).toString();
    c.sha256 = q.value(4).toString();
    c.sizeBytes = q.value(5).toLongLong();
    c.created = timeFrom(q.value(6));
    c.interrupted = q.value(7).toBool();
    return c;
}
const char* const kCheckpointColumns =
    "session_id, attempt, block, path, sha256, size_bytes, created, interrupted";

} // namespace

qint64 RecordBatch::rowCount() const {
    return episodesStarted.size() + episodesFinished.size() + transitions.size() + updates.size() +
           events.size() + checkpoints.size() + sessionStates.size();
}

void RecordBatch::clear() {
    episodesStarted.clear();
    episodesFinished.clear();
    transitions.clear();
    updates.clear();
    events.clear();
    checkpoints.clear();
    sessionStates.clear();
}

struct StudyDatabase::Impl {
    QString path;
    QString connectionName;
    QSqlDatabase db;
    int schemaVersion = 0;
    bool readOnlyConnection = false;

    ~Impl() {
        if (db.isValid()) {
            db.close();
            db = QSqlDatabase();
            QSqlDatabase::removeDatabase(connectionName);
        }
    }

    [[noreturn]] void fail(const QString& what) const { cotilt::app::fail(path, what); }

    // Prepares and runs `sql` with positional values; throws StorageError.
    QSqlQuery exec(const QString& sql, const QVariantList& values = {}) const {
        QSqlQuery q(db);
        q.setForwardOnly(true);
        if (!q.prepare(sql))
            fail(QStringLiteral("%1 (SQL: %2)").arg(q.lastError().text(), sql.left(120)));
        for (const QVariant& v : values) {
            // QtSql binds a null QString as NULL; a record's unset text is "".
            if (v.typeId() == QMetaType::QString && v.toString().isNull())
                q.addBindValue(QStringLiteral(""));
            else
                q.addBindValue(v);
        }
        if (!q.exec())
            fail(QStringLiteral("%1 (SQL: %2)").arg(q.lastError().text(), sql.left(120)));
        return q;
    }

    // The next row; false at the end. A row that cannot be read (a damaged
    // page) is an error, never a silent end of the result.
    bool next(QSqlQuery& q) const {
        if (q.next())
            return true;
        if (q.lastError().isValid())
            fail(QStringLiteral("cannot read: %1 (SQL: %2)")
                     .arg(q.lastError().text(), q.lastQuery().left(120)));
        return false;
    }

    // Nested transactions are savepoints inside the outermost one.
    mutable int depth = 0;
    void begin() const {
        exec(depth == 0 ? QStringLiteral("BEGIN IMMEDIATE")
                        : QStringLiteral("SAVEPOINT nested%1").arg(depth));
        ++depth;
    }
    void commit() const {
        --depth;
        try {
            exec(depth == 0 ? QStringLiteral("COMMIT")
                            : QStringLiteral("RELEASE nested%1").arg(depth));
        } catch (...) {
            ++depth; // still open: the caller's rollback() closes it
            throw;
        }
    }
    void rollback() const {
        --depth;
        QSqlQuery q(db);
        if (depth == 0) {
            q.exec(QStringLiteral("ROLLBACK"));
        } else {
            q.exec(QStringLiteral("ROLLBACK TO nested%1").arg(depth));
            q.exec(QStringLiteral("RELEASE nested%1").arg(depth));
        }
    }

    template <typename F>
    auto inTransaction(F&& body) const {
        begin();
        try {
            if constexpr (std::is_void_v<decltype(body())>) {
                body();
                commit();
            } else {
                auto result = body();
                commit();
                return result;
            }
        } catch (...) {
            rollback();
            throw;
        }
    }

    qint64 markInterrupted(qint64 sessionId, int attempt, int fromBlock) const {
        qint64 rows = 0;
        const QVariantList keys = {sessionId, attempt, fromBlock};
        rows += exec(QStringLiteral("UPDATE episodes SET interrupted = 1 WHERE session_id = ? AND "
                                    "attempt = ? AND block >= ? AND interrupted = 0"),
                     keys)
                    .numRowsAffected();
        rows += exec(QStringLiteral("UPDATE episodes SET status = 'aborted' WHERE session_id = ? "
                                    "AND attempt = ? AND status = 'running'"),
                     {sessionId, attempt})
                    .numRowsAffected();
        rows += exec(QStringLiteral("UPDATE updates SET interrupted = 1 WHERE session_id = ? AND "
                                    "attempt = ? AND block >= ? AND interrupted = 0"),
                     keys)
                    .numRowsAffected();
        rows += exec(QStringLiteral("UPDATE checkpoints SET interrupted = 1 WHERE session_id = ? "
                                    "AND attempt = ? AND block >= ? AND interrupted = 0"),
                     keys)
                    .numRowsAffected();
        return rows;
    }

    std::optional<SessionRecord> session(qint64 id) const {
        QSqlQuery q = exec(QStringLiteral("SELECT %1 FROM sessions WHERE id = ?")
                               .arg(QLatin1String(kSessionColumns)),
                           {id});
        if (!next(q))
            return std::nullopt;
        return sessionFrom(q);
    }

    void writeSessionRow(const SessionRecord& s) const {
        QSqlQuery q = exec(QStringLiteral("UPDATE sessions SET protocol_json = ?, layout_json = ?, "
                                          "partner = ?, backend = ?, preset = ?, seed = ?, "
                                          "started = ?, ended = ?, status = ?, "
                                          "last_completed_block = ?, attempt = ? WHERE id = ?"),
                           {s.protocolJson, s.layoutJson, s.partner, s.backend, s.preset,
                            QString::number(s.seed), timeValue(s.started), timeValue(s.ended),
                            sessionStatusName(s.status), s.lastCompletedBlock, s.attempt, s.id});
        if (q.numRowsAffected() == 0)
            fail(QStringLiteral("no session with id %1").arg(s.id));
    }
};

int StudyDatabase::currentSchemaVersion() {
    return latestSchemaVersion();
}

StudyDatabase::StudyDatabase(const QString& path)
    : d(std::make_unique<Impl>()) {
    d->path = path;
    if (path.trimmed().isEmpty())
        throw StorageError("study database: no file name given");
    const bool existed = QFileInfo::exists(path);
    const QString createdFolder = prepareLocation(path);
    auto removeWhatWeMade = [&] {
        if (!existed) {
            QFile::remove(path);
            QFile::remove(path + QStringLiteral("-wal"));
            QFile::remove(path + QStringLiteral("-shm"));
        }
        if (!createdFolder.isEmpty()) {
            std::error_code ec;
            std::filesystem::remove_all(QFile::encodeName(createdFolder).constData(), ec);
        }
    };

    int version = 0;
    if (existed) {
        if (!looksLikeSqlite(path)) {
            fail(path, QStringLiteral("not an SQLite database (a study file starts with "
                                      "\"SQLite format 3\"); choose another file"));
        }
        version = probeSchemaVersion(path);
        if (version > latestSchemaVersion()) {
            fail(path, QStringLiteral("the file's schema version %1 is newer than this cotilt "
                                      "supports (%2); open it with a newer cotilt. The file was "
                                      "not changed.")
                           .arg(version)
                           .arg(latestSchemaVersion()));
        }
    }

    d->connectionName = uniqueConnectionName();
    d->db = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), d->connectionName);
    d->db.setDatabaseName(path);
    // Writers on other connections (the recorder, the GUI) wait for each other.
    d->db.setConnectOptions(QStringLiteral("QSQLITE_BUSY_TIMEOUT=5000"));
    try {
        if (!d->db.open())
            fail(path, QStringLiteral("cannot open: %1").arg(d->db.lastError().text()));
        {
            QSqlQuery wal = d->exec(QStringLiteral("PRAGMA journal_mode = WAL"));
            const bool isWal = wal.next() && wal.value(0).toString().compare(
                                                 QLatin1String("wal"), Qt::CaseInsensitive) == 0;
            wal.finish(); // an open statement would block the migration's COMMIT
            if (!isWal) {
                fail(path, QStringLiteral("cannot switch to WAL journal mode (the folder must "
                                          "allow shared-memory files; network file systems do "
                                          "not)"));
            }
        }
        // FULL: each commit is fsync'ed, so a power cut loses nothing already
        // committed (NORMAL in WAL mode survives a crashed process but may lose
        // the last commits on power loss). The recorder commits about once a
        // second, so the extra fsync costs nothing that matters.
        d->exec(QStringLiteral("PRAGMA synchronous = FULL"));
        d->exec(QStringLiteral("PRAGMA foreign_keys = ON"));
        if (!existed)
            version = 0;
        else
            version = readSchemaVersion(d->db, path);
        if (version > latestSchemaVersion()) {
            fail(path, QStringLiteral("the file's schema version %1 is newer than this cotilt "
                                      "supports (%2); open it with a newer cotilt")
                           .arg(version)
                           .arg(latestSchemaVersion()));
        }
        migrateSchema(d->db, path, version, latestSchemaVersion());
        d->schemaVersion = latestSchemaVersion();
    } catch (...) {
        d.reset(); // closes and removes the connection before the files go
        removeWhatWeMade();
        throw;
    }
}

QStringList StudyDatabase::integrityProblems(const QString& path) {
    if (!QFileInfo::exists(path))
        return {};
    if (!looksLikeSqlite(path))
        return {QStringLiteral("not an SQLite database")};
    return quickCheck(path);
}

StudyDatabase StudyDatabase::open(const QString& path) {
    return StudyDatabase(path);
}

StudyDatabase::~StudyDatabase() = default;
StudyDatabase::StudyDatabase(StudyDatabase&& other) noexcept = default;
StudyDatabase& StudyDatabase::operator=(StudyDatabase&& other) noexcept = default;

QString StudyDatabase::path() const {
    return d->path;
}
int StudyDatabase::schemaVersion() const {
    return d->schemaVersion;
}
QString StudyDatabase::connectionName() const {
    return d->connectionName;
}
QSqlDatabase StudyDatabase::connection() const {
    return d->db;
}

// ---- subjects -------------------------------------------------------------

SubjectRecord StudyDatabase::addSubject(const SubjectRecord& subject) {
    SubjectRecord s = subject;
    s.code = s.code.trimmed();
    if (s.code.isEmpty())
        d->fail(QStringLiteral("a subject needs a code (e.g. \"S01\")"));
    if (subjectByCode(s.code))
        d->fail(QStringLiteral("subject code '%1' already exists").arg(s.code));
    if (!s.created.isValid())
        s.created = QDateTime::currentDateTimeUtc();
    QSqlQuery q = d->exec(
        QStringLiteral("INSERT INTO subjects (code, age, sex, handedness, notes, "
                       "created, archived) VALUES (?, ?, ?, ?, ?, ?, ?)"),
        {s.code, s.age, s.sex, s.handedness, s.notes, timeValue(s.created), s.archived ? 1 : 0});
    s.id = q.lastInsertId().toLongLong();
    return s;
}

void StudyDatabase::updateSubject(const SubjectRecord& subject) {
    const QString code = subject.code.trimmed();
    if (code.isEmpty())
        d->fail(QStringLiteral("a subject needs a code (e.g. \"S01\")"));
    const auto other = subjectByCode(code);
    if (other && other->id != subject.id)
        d->fail(QStringLiteral("subject code '%1' already exists").arg(code));
    QSqlQuery q = d->exec(QStringLiteral("UPDATE subjects SET code = ?, age = ?, sex = ?, "
                                         "handedness = ?, notes = ?, archived = ? WHERE id = ?"),
                          {code, subject.age, subject.sex, subject.handedness, subject.notes,
                           subject.archived ? 1 : 0, subject.id});
    if (q.numRowsAffected() == 0)
        d->fail(QStringLiteral("no subject with id %1").arg(subject.id));
}

void StudyDatabase::setSubjectArchived(qint64 subjectId, bool archived) {
    QSqlQuery q = d->exec(QStringLiteral("UPDATE subjects SET archived = ? WHERE id = ?"),
                          {archived ? 1 : 0, subjectId});
    if (q.numRowsAffected() == 0)
        d->fail(QStringLiteral("no subject with id %1").arg(subjectId));
}

std::optional<SubjectRecord> StudyDatabase::subject(qint64 subjectId) const {
    QSqlQuery q = d->exec(
        QStringLiteral("SELECT %1 FROM subjects WHERE id = ?").arg(QLatin1String(kSubjectColumns)),
        {subjectId});
    if (!d->next(q))
        return std::nullopt;
    return subjectFrom(q);
}

std::optional<SubjectRecord> StudyDatabase::subjectByCode(const QString& code) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM subjects WHERE code = ?")
                              .arg(QLatin1String(kSubjectColumns)),
                          {code.trimmed()});
    if (!d->next(q))
        return std::nullopt;
    return subjectFrom(q);
}

QVector<SubjectRecord> StudyDatabase::subjects(bool includeArchived) const {
    QSqlQuery q =
        d->exec(QStringLiteral("SELECT %1 FROM subjects %2 ORDER BY code")
                    .arg(QLatin1String(kSubjectColumns),
                         includeArchived ? QString() : QStringLiteral("WHERE archived = 0")));
    QVector<SubjectRecord> out;
    while (d->next(q))
        out.push_back(subjectFrom(q));
    return out;
}

// ---- sessions -------------------------------------------------------------

SessionRecord StudyDatabase::createSession(const SessionRecord& session) {
    if (!subject(session.subjectId))
        d->fail(QStringLiteral("cannot create a session: no subject with id %1")
                    .arg(session.subjectId));
    SessionRecord s = session;
    QSqlQuery q = d->exec(
        QStringLiteral("INSERT INTO sessions (subject_id, protocol_json, layout_json, partner, "
                       "backend, preset, seed, started, ended, status, last_completed_block, "
                       "attempt) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"),
        {s.subjectId, s.protocolJson, s.layoutJson, s.partner, s.backend, s.preset,
         QString::number(s.seed), timeValue(s.started), timeValue(s.ended),
         sessionStatusName(s.status), s.lastCompletedBlock, s.attempt});
    s.id = q.lastInsertId().toLongLong();
    return s;
}

void StudyDatabase::updateSession(const SessionRecord& session) {
    d->writeSessionRow(session);
}

void StudyDatabase::setSessionStatus(qint64 sessionId, SessionStatus status) {
    QSqlQuery q = d->exec(QStringLiteral("UPDATE sessions SET status = ? WHERE id = ?"),
                          {sessionStatusName(status), sessionId});
    if (q.numRowsAffected() == 0)
        d->fail(QStringLiteral("no session with id %1").arg(sessionId));
}

void StudyDatabase::setLastCompletedBlock(qint64 sessionId, int block) {
    QSqlQuery q =
        d->exec(QStringLiteral("UPDATE sessions SET last_completed_block = ? WHERE id = ?"),
                {block, sessionId});
    if (q.numRowsAffected() == 0)
        d->fail(QStringLiteral("no session with id %1").arg(sessionId));
}

std::optional<SessionRecord> StudyDatabase::session(qint64 sessionId) const {
    return d->session(sessionId);
}

QVector<SessionRecord> StudyDatabase::sessions() const {
    QSqlQuery q = d->exec(
        QStringLiteral("SELECT %1 FROM sessions ORDER BY id").arg(QLatin1String(kSessionColumns)));
    QVector<SessionRecord> out;
    while (d->next(q))
        out.push_back(sessionFrom(q));
    return out;
}

QVector<SessionRecord> StudyDatabase::sessionsForSubject(qint64 subjectId) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM sessions WHERE subject_id = ? ORDER BY id")
                              .arg(QLatin1String(kSessionColumns)),
                          {subjectId});
    QVector<SessionRecord> out;
    while (d->next(q))
        out.push_back(sessionFrom(q));
    return out;
}

QVector<SessionRecord> StudyDatabase::findInterruptedSessions() const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM sessions WHERE status IN ('running', "
                                         "'paused', 'interrupted') ORDER BY id")
                              .arg(QLatin1String(kSessionColumns)));
    QVector<SessionRecord> out;
    while (d->next(q))
        out.push_back(sessionFrom(q));
    return out;
}

qint64 StudyDatabase::markAttemptInterrupted(qint64 sessionId, int attempt, int fromBlock) {
    return d->inTransaction([&] { return d->markInterrupted(sessionId, attempt, fromBlock); });
}

SessionRecord StudyDatabase::beginResume(qint64 sessionId) {
    return d->inTransaction([&] {
        auto s = d->session(sessionId);
        if (!s)
            d->fail(QStringLiteral("cannot resume: no session with id %1").arg(sessionId));
        if (s->status == SessionStatus::Completed || s->status == SessionStatus::Aborted) {
            d->fail(QStringLiteral("cannot resume session %1: it is %2")
                        .arg(sessionId)
                        .arg(sessionStatusName(s->status)));
        }
        const int fromBlock = s->lastCompletedBlock + 1;
        const qint64 marked = d->markInterrupted(sessionId, s->attempt, fromBlock);
        const int previous = s->attempt;
        s->attempt += 1;
        s->status = SessionStatus::Running;
        s->ended = QDateTime();
        d->writeSessionRow(*s);
        d->exec(QStringLiteral("INSERT OR IGNORE INTO events (session_id, attempt, time, type, "
                               "detail, episode_seq) VALUES (?, ?, ?, 'resume', ?, -1)"),
                {sessionId, s->attempt, timeValue(QDateTime::currentDateTimeUtc()),
                 QStringLiteral("attempt %1 resumes at block %2; %3 rows of attempt %4 marked "
                                "interrupted or aborted")
                     .arg(s->attempt)
                     .arg(fromBlock)
                     .arg(marked)
                     .arg(previous)});
        return *s;
    });
}

// ---- writes ---------------------------------------------------------------

void StudyDatabase::writeBatch(const RecordBatch& batch) {
    if (batch.isEmpty())
        return;
    d->inTransaction([&] {
        if (!batch.episodesStarted.isEmpty() || !batch.episodesFinished.isEmpty()) {
            const QString columns = QStringLiteral(
                "(session_id, attempt, seq, block, phase, idx, steps, reached, score, "
                "episode_return, "
                "status, partner, agent_mode) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
            auto values = [](const EpisodeRecord& e) {
                return QVariantList{e.sessionId,
                                    e.attempt,
                                    e.seq,
                                    e.block,
                                    phaseName(e.phase),
                                    e.index,
                                    e.steps,
                                    e.reached ? 1 : 0,
                                    e.score,
                                    e.episodeReturn,
                                    episodeStatusName(e.status),
                                    e.partner,
                                    e.agentMode};
            };
            for (const EpisodeRecord& e : batch.episodesStarted)
                d->exec(QStringLiteral("INSERT OR IGNORE INTO episodes ") + columns, values(e));
            for (const EpisodeRecord& e : batch.episodesFinished) {
                d->exec(
                    QStringLiteral("INSERT INTO episodes ") + columns +
                        QStringLiteral(
                            " ON CONFLICT(session_id, attempt, seq) DO UPDATE SET "
                            "block = excluded.block, phase = excluded.phase, idx = excluded.idx, "
                            "steps = excluded.steps, reached = excluded.reached, "
                            "score = excluded.score, episode_return = excluded.episode_return, "
                            "status = excluded.status, partner = excluded.partner, "
                            "agent_mode = excluded.agent_mode"),
                    values(e));
            }
        }
        if (!batch.transitions.isEmpty()) {
            QSqlQuery q(d->db);
            q.prepare(QStringLiteral(
                "INSERT OR IGNORE INTO transitions (session_id, attempt, episode_seq, t, s_x, s_y, "
                "s_vx, s_vy, s_tilt_x, s_tilt_y, agent_action, human_command, reward, next_x, "
                "next_y, next_vx, next_vy, next_tilt_x, next_tilt_y, done) VALUES (?, ?, ?, ?, ?, "
                "?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"));
            for (const TransitionRecord& t : batch.transitions) {
                q.addBindValue(t.sessionId);
                q.addBindValue(t.attempt);
                q.addBindValue(t.episodeSeq);
                q.addBindValue(t.t);
                for (float v : t.state)
                    q.addBindValue(double(v));
                q.addBindValue(double(t.agentAction));
                q.addBindValue(double(t.humanCommand));
                q.addBindValue(double(t.reward));
                for (float v : t.nextState)
                    q.addBindValue(double(v));
                q.addBindValue(t.done ? 1 : 0);
                if (!q.exec())
                    d->fail(
                        QStringLiteral("cannot write a transition: %1").arg(q.lastError().text()));
            }
        }
        if (!batch.updates.isEmpty()) {
            QSqlQuery q(d->db);
            q.prepare(QStringLiteral("INSERT OR IGNORE INTO updates (session_id, attempt, block, "
                                     "update_index, critic_loss, actor_loss, alpha, entropy) "
                                     "VALUES (?, ?, ?, ?, ?, ?, ?, ?)"));
            for (const UpdateRecord& u : batch.updates) {
                q.addBindValue(u.sessionId);
                q.addBindValue(u.attempt);
                q.addBindValue(u.block);
                q.addBindValue(u.updateIndex);
                q.addBindValue(double(u.criticLoss));
                q.addBindValue(double(u.actorLoss));
                q.addBindValue(double(u.alpha));
                q.addBindValue(double(u.entropy));
                if (!q.exec())
                    d->fail(QStringLiteral("cannot write an update: %1").arg(q.lastError().text()));
            }
        }
        for (const EventRecord& e : batch.events) {
            d->exec(QStringLiteral("INSERT OR IGNORE INTO events (session_id, attempt, time, type, "
                                   "detail, episode_seq) VALUES (?, ?, ?, ?, ?, ?)"),
                    {e.sessionId, e.attempt, timeValue(e.time), e.type, e.detail, e.episodeSeq});
        }
        for (const CheckpointRecord& c : batch.checkpoints) {
            d->exec(QStringLiteral("INSERT INTO checkpoints (session_id, attempt, block, path, "
                                   "sha256, size_bytes, created) VALUES (?, ?, ?, ?, ?, ?, ?) "
                                   "ON CONFLICT(session_id, attempt, block) DO UPDATE SET "
                                   "path = excluded.path, sha256 = excluded.sha256, "
                                   "size_bytes = excluded.size_bytes, created = excluded.created"),
                    {c.sessionId, c.attempt, c.block, c.path, c.sha256, c.sizeBytes,
                     timeValue(c.created)});
        }
        for (const SessionRecord& s : batch.sessionStates) {
            QSqlQuery q =
                d->exec(QStringLiteral("UPDATE sessions SET status = ?, started = "
                                       "COALESCE(?, started), ended = ?, "
                                       "last_completed_block = ?, attempt = ? WHERE id = ?"),
                        {sessionStatusName(s.status), timeValue(s.started), timeValue(s.ended),
                         s.lastCompletedBlock, s.attempt, s.id});
            if (q.numRowsAffected() == 0)
                d->fail(QStringLiteral("no session with id %1").arg(s.id));
        }
    });
}

// ---- meta, provenance, transactions ---------------------------------------

std::optional<QString> StudyDatabase::metaValue(const QString& key) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT value FROM meta WHERE key = ?"), {key});
    if (!d->next(q))
        return std::nullopt;
    return q.value(0).toString();
}

void StudyDatabase::setMetaValue(const QString& key, const QString& value) {
    d->exec(QStringLiteral("INSERT INTO meta (key, value) VALUES (?, ?) ON CONFLICT(key) DO "
                           "UPDATE SET value = excluded.value"),
            {key, value});
}

void StudyDatabase::setProvenance(const SessionProvenance& p) {
    d->exec(QStringLiteral("INSERT INTO session_provenance (session_id, sweep_sha256, job_id, "
                           "cell_id, cell_json, source_session_id, merged) VALUES (?, ?, ?, ?, ?, "
                           "?, ?) ON CONFLICT(session_id) DO UPDATE SET sweep_sha256 = "
                           "excluded.sweep_sha256, job_id = excluded.job_id, cell_id = "
                           "excluded.cell_id, cell_json = excluded.cell_json, source_session_id "
                           "= excluded.source_session_id, merged = excluded.merged"),
            {p.sessionId, p.sweepSha256, p.jobId, p.cellId, p.cellJson, p.sourceSessionId,
             timeValue(p.merged.isValid() ? p.merged : QDateTime::currentDateTimeUtc())});
}

namespace {
const char* const kProvenanceColumns =
    "session_id, sweep_sha256, job_id, cell_id, cell_json, source_session_id, merged";
SessionProvenance provenanceFrom(const QSqlQuery& q) {
    SessionProvenance p;
    p.sessionId = q.value(0).toLongLong();
    p.sweepSha256 = q.value(1).toString();
    p.jobId = q.value(2).toString();
    p.cellId = q.value(3).toString();
    p.cellJson = q.value(4).toString();
    p.sourceSessionId = q.value(5).toLongLong();
    p.merged = timeFrom(q.value(6));
    return p;
}
} // namespace

std::optional<SessionProvenance> StudyDatabase::provenance(qint64 sessionId) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM session_provenance WHERE session_id = ?")
                              .arg(QLatin1String(kProvenanceColumns)),
                          {sessionId});
    if (!d->next(q))
        return std::nullopt;
    return provenanceFrom(q);
}

QVector<SessionProvenance> StudyDatabase::provenances() const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM session_provenance ORDER BY session_id")
                              .arg(QLatin1String(kProvenanceColumns)));
    QVector<SessionProvenance> out;
    while (d->next(q))
        out.push_back(provenanceFrom(q));
    return out;
}

void StudyDatabase::transaction(const std::function<void()>& body) {
    d->inTransaction([&] { body(); });
}

// ---- queries --------------------------------------------------------------

QVector<EpisodeRecord> StudyDatabase::episodes(qint64 sessionId, const EpisodeQuery& query) const {
    QString sql = QStringLiteral("SELECT %1 FROM episodes WHERE session_id = ?")
                      .arg(QLatin1String(kEpisodeColumns));
    QVariantList values = {sessionId};
    if (query.attempt) {
        sql += QStringLiteral(" AND attempt = ?");
        values << *query.attempt;
    }
    if (query.block) {
        sql += QStringLiteral(" AND block = ?");
        values << *query.block;
    }
    if (query.phase) {
        sql += QStringLiteral(" AND phase = ?");
        values << phaseName(*query.phase);
    }
    if (!query.includeInterrupted)
        sql += QStringLiteral(" AND interrupted = 0");
    if (query.completedOnly)
        sql += QStringLiteral(" AND status = 'completed'");
    sql += QStringLiteral(" ORDER BY attempt, seq");
    QSqlQuery q = d->exec(sql, values);
    QVector<EpisodeRecord> out;
    while (d->next(q))
        out.push_back(episodeFrom(q));
    return out;
}

QVector<BlockScores> StudyDatabase::scoresByBlock(qint64 sessionId, Phase phase) const {
    EpisodeQuery query;
    query.phase = phase;
    query.includeInterrupted = false;
    query.completedOnly = true;
    std::map<int, BlockScores> byBlock;
    for (const EpisodeRecord& e : episodes(sessionId, query)) {
        BlockScores& b = byBlock[e.block];
        b.block = e.block;
        b.scores.push_back(e.score);
        if (e.reached)
            ++b.reachedCount;
    }
    QVector<BlockScores> out;
    for (auto& [block, scores] : byBlock)
        out.push_back(scores);
    return out;
}

QVector<TransitionRecord> StudyDatabase::transitions(qint64 sessionId, int attempt,
                                                     qint64 episodeSeq) const {
    QSqlQuery q =
        d->exec(QStringLiteral(
                    "SELECT session_id, attempt, episode_seq, t, s_x, s_y, s_vx, s_vy, s_tilt_x, "
                    "s_tilt_y, agent_action, human_command, reward, next_x, next_y, next_vx, "
                    "next_vy, next_tilt_x, next_tilt_y, done FROM transitions WHERE session_id "
                    "= ? AND attempt = ? AND episode_seq = ? ORDER BY t"),
                {sessionId, attempt, episodeSeq});
    QVector<TransitionRecord> out;
    while (d->next(q)) {
        TransitionRecord t;
        t.sessionId = q.value(0).toLongLong();
        t.attempt = q.value(1).toInt();
        t.episodeSeq = q.value(2).toLongLong();
        t.t = q.value(3).toInt();
        for (int i = 0; i < 6; ++i)
            t.state[size_t(i)] = float(q.value(4 + i).toDouble());
        t.agentAction = float(q.value(10).toDouble());
        t.humanCommand = float(q.value(11).toDouble());
        t.reward = float(q.value(12).toDouble());
        for (int i = 0; i < 6; ++i)
            t.nextState[size_t(i)] = float(q.value(13 + i).toDouble());
        t.done = q.value(19).toBool();
        out.push_back(t);
    }
    return out;
}

qint64 StudyDatabase::transitionCount(qint64 sessionId) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT count(*) FROM transitions WHERE session_id = ?"),
                          {sessionId});
    return d->next(q) ? q.value(0).toLongLong() : 0;
}

QVector<UpdateRecord> StudyDatabase::updates(qint64 sessionId, bool includeInterrupted) const {
    QSqlQuery q =
        d->exec(QStringLiteral("SELECT session_id, attempt, block, update_index, "
                               "critic_loss, actor_loss, alpha, entropy, interrupted "
                               "FROM updates WHERE session_id = ? %1 ORDER BY attempt, "
                               "update_index")
                    .arg(includeInterrupted ? QString() : QStringLiteral("AND interrupted = 0")),
                {sessionId});
    QVector<UpdateRecord> out;
    while (d->next(q)) {
        UpdateRecord u;
        u.sessionId = q.value(0).toLongLong();
        u.attempt = q.value(1).toInt();
        u.block = q.value(2).toInt();
        u.updateIndex = q.value(3).toLongLong();
        u.criticLoss = float(q.value(4).toDouble());
        u.actorLoss = float(q.value(5).toDouble());
        u.alpha = float(q.value(6).toDouble());
        u.entropy = float(q.value(7).toDouble());
        u.interrupted = q.value(8).toBool();
        out.push_back(u);
    }
    return out;
}

QVector<EventRecord> StudyDatabase::events(qint64 sessionId) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT session_id, attempt, time, type, detail, "
                                         "episode_seq FROM events WHERE session_id = ? ORDER BY "
                                         "time, id"),
                          {sessionId});
    QVector<EventRecord> out;
    while (d->next(q)) {
        EventRecord e;
        e.sessionId = q.value(0).toLongLong();
        e.attempt = q.value(1).toInt();
        e.time = timeFrom(q.value(2));
        e.type = q.value(3).toString();
        e.detail = q.value(4).toString();
        e.episodeSeq = q.value(5).toLongLong();
        out.push_back(e);
    }
    return out;
}

QVector<CheckpointRecord> StudyDatabase::checkpoints(qint64 sessionId) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM checkpoints WHERE session_id = ? ORDER BY "
                                         "block, attempt")
                              .arg(QLatin1String(kCheckpointColumns)),
                          {sessionId});
    QVector<CheckpointRecord> out;
    while (d->next(q))
        out.push_back(checkpointFrom(q));
    return out;
}

std::optional<CheckpointRecord> StudyDatabase::checkpointForBlock(qint64 sessionId,
                                                                  int block) const {
    QSqlQuery q = d->exec(QStringLiteral("SELECT %1 FROM checkpoints WHERE session_id = ? AND "
                                         "block = ? AND interrupted = 0 ORDER BY attempt DESC "
                                         "LIMIT 1")
                              .arg(QLatin1String(kCheckpointColumns)),
                          {sessionId, block});
    if (!d->next(q))
        return std::nullopt;
    return checkpointFrom(q);
}

// ---- read-only connections (the session browser, replay, cotilt-report) ----

StudyDatabase::StudyDatabase(std::unique_ptr<Impl> impl)
    : d(std::move(impl)) {}

bool StudyDatabase::isReadOnlyConnection() const {
    return d->readOnlyConnection;
}

StudyDatabase StudyDatabase::openReadOnly(const QString& path) {
    if (path.trimmed().isEmpty())
        throw StorageError("study database: no file name given");
    const QFileInfo info(path);
    if (!info.exists())
        fail(path, QStringLiteral("no such study database file"));
    if (!info.isFile())
        fail(path, QStringLiteral("is not a regular file"));
    if (!looksLikeSqlite(path) || info.size() == 0) {
        fail(path, QStringLiteral("not an SQLite database (a study file starts with \"SQLite "
                                  "format 3\"); choose another file"));
    }
    const int version = probeSchemaVersion(path);
    if (version > latestSchemaVersion()) {
        fail(path, QStringLiteral("the file's schema version %1 is newer than this cotilt "
                                  "supports (%2); open it with a newer cotilt. The file was not "
                                  "changed.")
                       .arg(version)
                       .arg(latestSchemaVersion()));
    }
    if (version < latestSchemaVersion()) {
        fail(path, QStringLiteral("the file's schema version %1 is older than this cotilt's (%2) "
                                  "and a read-only connection cannot migrate it; open it once "
                                  "with cotilt or cotilt-run, which migrates it")
                       .arg(version)
                       .arg(latestSchemaVersion()));
    }
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    impl->readOnlyConnection = true;
    impl->connectionName = uniqueConnectionName();
    impl->db = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), impl->connectionName);
    impl->db.setDatabaseName(path);
    impl->db.setConnectOptions(QStringLiteral("QSQLITE_OPEN_READONLY;QSQLITE_BUSY_TIMEOUT=5000"));
    if (!impl->db.open())
        fail(path, QStringLiteral("cannot open for reading: %1").arg(impl->db.lastError().text()));
    impl->schemaVersion = readSchemaVersion(impl->db, path);
    return StudyDatabase(std::move(impl));
}

} // namespace cotilt::app
