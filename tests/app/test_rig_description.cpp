// Schema step 4: sessions.rig_description, the rig a session last ran with.
// An older (version 3) file is migrated with the column filled from its
// "backend-config" events; a new rig session writes it when it starts; and
// ExperimentController::recordedBackendConfig reads the column, not the events.

#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/schema.h"
#include "cotilt/app/study_database.h"
#include "cotilt/sim/layout.h"
#include "support/session_support.h"

#include <QJsonDocument>
#include <QJsonObject>
#include <QSqlDatabase>
#include <QSqlQuery>
#include <QTemporaryDir>
#include <QtTest>

using namespace cotilt;
using namespace cotilt::app;

namespace {

QString sha(const QString& description) {
    return QJsonDocument::fromJson(description.toUtf8())
        .object()
        .value("calibrationSha256")
        .toString();
}

const char* const kRigA = R"({"robot":"10.0.0.5:30003/30002","calibration":"/a.json",)"
                          R"("calibrationSha256":"aaa"})";
const char* const kRigB = R"({"robot":"10.0.0.5:30003/30002","calibration":"/b.json",)"
                          R"("calibrationSha256":"bbb"})";

} // namespace

class TestRigDescription : public QObject {
    Q_OBJECT
private slots:
    void stepFourAddsTheColumn() {
        const auto& steps = schemaMigrations();
        QVERIFY(steps.size() >= 4);
        QCOMPARE(steps[3].toVersion, 4);
        QVERIFY(steps[3].description.contains("rig_description"));
        QVERIFY(latestSchemaVersion() >= 4);
    }

    void aVersionThreeFileIsFilledFromItsEvents() {
        QTemporaryDir dir;
        const QString path = dir.filePath("v3.sqlite");
        const QString name = QStringLiteral("make-v3");
        {
            QSqlDatabase raw = QSqlDatabase::addDatabase(QStringLiteral("QSQLITE"), name);
            raw.setDatabaseName(path);
            QVERIFY(raw.open());
            migrateSchema(raw, path, 0, 3); // a file as schema 3 left it
            QCOMPARE(readSchemaVersion(raw, path), 3);
            QSqlQuery q(raw);
            QVERIFY(q.exec("INSERT INTO subjects (code, created) VALUES ('S01', "
                           "'2026-12-01T10:00:00.000Z')"));
            // 1: a rig session resumed with another calibration, then once
            // without a description; 2: a simulated session; 3: a rig
            // session whose only event is an unchecked resume.
            for (const char* backend : {"rig", "sim", "rig"})
                QVERIFY(q.exec(QStringLiteral("INSERT INTO sessions (subject_id, protocol_json, "
                                              "backend, status) VALUES (1, '{}', '%1', "
                                              "'interrupted')")
                                   .arg(backend)));
            auto event = [&](int session, int attempt, int second, const QString& detail) {
                q.prepare("INSERT INTO events (session_id, attempt, time, type, detail) VALUES "
                          "(?, ?, ?, 'backend-config', ?)");
                q.addBindValue(session);
                q.addBindValue(attempt);
                q.addBindValue(
                    QStringLiteral("2026-12-01T10:00:%1.000Z").arg(second, 2, 10, QChar('0')));
                q.addBindValue(detail);
                QVERIFY(q.exec());
            };
            // Inserted out of time order: the newest by time wins, not the last row.
            event(1, 1, 20, kRigB);
            event(1, 0, 10, kRigA);
            event(1, 2, 30, R"({"unchecked":"resumed without a description of the rig"})");
            event(3, 1, 40, R"({"unchecked":"resumed without a description of the rig"})");
            QVERIFY(q.exec("INSERT INTO events (session_id, attempt, time, type, detail) VALUES "
                           "(1, 2, '2026-12-01T10:00:50.000Z', 'pause', 'calibrationSha256')"));
            raw.close();
        }
        QSqlDatabase::removeDatabase(name);

        StudyDatabase db(path);
        QCOMPARE(db.schemaVersion(), StudyDatabase::currentSchemaVersion());
        QCOMPARE(db.session(1)->rigDescription, QString(kRigB));
        QVERIFY(db.session(2)->rigDescription.isEmpty());
        QVERIFY(db.session(3)->rigDescription.isEmpty());
        QCOMPARE(ExperimentController::recordedBackendConfig(db, 1).value("calibration"),
                 QJsonValue("/b.json"));
        QVERIFY(ExperimentController::recordedBackendConfig(db, 2).isEmpty());
        QVERIFY(ExperimentController::recordedBackendConfig(db, 3).isEmpty());
        // Every row and event is still there.
        QCOMPARE(db.sessions().size(), 3);
        QCOMPARE(db.events(1).size(), 4);
    }

    void aNewRigSessionWritesItWhenItStarts() {
        QTemporaryDir dir;
        const QString path = dir.filePath("study.sqlite");
        const qint64 subject = testing::addSubject(path);
        SessionSetup setup;
        setup.protocol = loadProtocol("smoke", COTILT_RESOURCES_DIR);
        setup.layout = testing::paperLayout();
        setup.partner = PartnerChoice::parse("intermediate");
        setup.backend = Backend::Rig;
        setup.environmentFactory = [](quint64) -> std::unique_ptr<sim::Environment> {
            throw std::runtime_error("rig: not here (no robot in this test)");
        };
        setup.backendConfig = kRigA;
        qint64 id = 0;
        {
            ExperimentController c(path);
            id = c.prepareSession(subject, setup);
            QVERIFY(!c.run().completed); // the rig never came up; the attempt started
        }
        StudyDatabase db(path);
        QCOMPARE(db.session(id)->rigDescription, QString(kRigA));
        QCOMPARE(sha(db.session(id)->rigDescription), QString("aaa"));

        // A simulated session has none.
        SessionSetup simSetup = setup;
        simSetup.backend = Backend::Sim;
        simSetup.environmentFactory = {};
        simSetup.backendConfig.clear();
        ExperimentController c(path);
        const qint64 simId = c.prepareSession(subject, simSetup);
        QVERIFY(db.session(simId)->rigDescription.isEmpty());
    }

    void theReaderReadsTheColumn() {
        QTemporaryDir dir;
        const QString path = dir.filePath("study.sqlite");
        StudyDatabase db(path);
        SubjectRecord r;
        r.code = "S01";
        SessionRecord s;
        s.subjectId = db.addSubject(r).id;
        s.backend = "rig";
        s.rigDescription = kRigB;
        s = db.createSession(s);
        // No event at all: the row alone says what the rig ran with.
        QVERIFY(db.events(s.id).isEmpty());
        QCOMPARE(db.session(s.id)->rigDescription, QString(kRigB));
        QCOMPARE(sha(QString::fromUtf8(
                     QJsonDocument(ExperimentController::recordedBackendConfig(db, s.id))
                         .toJson(QJsonDocument::Compact))),
                 QString("bbb"));
        // A later description recorded as an event replaces it; an unchecked one does not.
        RecordBatch batch;
        EventRecord e;
        e.sessionId = s.id;
        e.attempt = 1;
        e.time = QDateTime(QDate(2026, 12, 2), QTime(9, 0), Qt::UTC);
        e.type = "backend-config";
        e.detail = kRigA;
        batch.events.push_back(e);
        e.time = e.time.addSecs(5);
        e.detail = R"({"unchecked":"resumed without a description of the rig"})";
        batch.events.push_back(e);
        db.writeBatch(batch);
        QCOMPARE(ExperimentController::recordedBackendConfig(db, s.id).value("calibrationSha256"),
                 QJsonValue("aaa"));
    }
};

QTEST_GUILESS_MAIN(TestRigDescription)
#include "test_rig_description.moc"
