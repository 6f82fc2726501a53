// Issue 11, the study design in the GUI (offscreen): the dialog filled and
// saved reads back equal; a bad design is refused naming the field (in the
// dialog and when the Session panel loads a file); the panel proposes the
// design's next subject, sets it up, and the session it starts runs the
// subject's order (S02 counterbalanced: human–human trials before learning).

#include "gui_test_support.h"

#include "study_design_dialog.h"

#include "cotilt/app/study_design.h"

#include <QSignalSpy>
#include <QSqlQuery>

using namespace cotilt;
using namespace cotilt::ui;

class TestStudyDesignGui : public QObject {
    Q_OBJECT
    QTemporaryDir m_dir;

private slots:
    void initTestCase() {
        test::prepareApplication();
        QVERIFY(m_dir.isValid());
    }

    void dialogSavesWhatReloadsEqual() {
        StudyDesignDialog dialog(COTILT_RESOURCES_DIR);
        QTest::keyClicks(dialog.nameEdit(), "pilot study");
        dialog.protocolBox()->setCurrentText("smoke");
        dialog.layoutBox()->setCurrentText("open");
        dialog.presetBox()->setCurrentText("sb3");
        dialog.subjectsBox()->setValue(6);
        QVERIFY(SessionPanel::selectData(dialog.orderBox(), "alternating"));
        dialog.seedBox()->setValue(42);
        const QString path = m_dir.filePath("pilot.json");
        QVERIFY2(dialog.saveTo(path), qPrintable(dialog.errorLabel()->text()));
        QCOMPARE(dialog.savedPath(), path);

        const app::StudyDesign back = app::loadStudyDesignFile(path);
        QCOMPARE(back.name, QString("pilot study"));
        QCOMPARE(back.protocol, QString("smoke"));
        QCOMPARE(back.layout, QString("open"));
        QCOMPARE(back.preset, QString("sb3"));
        QCOMPARE(back.humanHumanPartner, QString("simulated-expert"));
        QCOMPARE(back.subjects, 6);
        QCOMPARE(back.order, app::ConditionOrder::Alternating);
        QCOMPARE(back.seed, quint64(42));
        QVERIFY(back == dialog.design());
        // Loaded into a new dialog, it shows the same design.
        StudyDesignDialog again(COTILT_RESOURCES_DIR);
        again.setDesign(back);
        QVERIFY(again.design() == back);
    }

    void dialogRefusesNamingTheField() {
        StudyDesignDialog dialog(COTILT_RESOURCES_DIR);
        dialog.protocolBox()->setCurrentText("smoke");
        dialog.presetBox()->setCurrentText("fast");
        const QString path = m_dir.filePath("refused.json");
        QVERIFY(!dialog.saveTo(path));
        QVERIFY2(dialog.errorLabel()->text().contains("refused.json: preset: \"fast\""),
                 qPrintable(dialog.errorLabel()->text()));
        QVERIFY(!QFile::exists(path));
        dialog.presetBox()->setCurrentText("paper");
        dialog.protocolBox()->setCurrentText("exp9");
        QVERIFY(!dialog.saveTo(path));
        QVERIFY2(dialog.errorLabel()->text().contains("refused.json: protocol: "),
                 qPrintable(dialog.errorLabel()->text()));
        QVERIFY(!QFile::exists(path));
    }

    void panelProposesTheNextSubjectAndRunsItsOrder() {
        MainWindow window(COTILT_RESOURCES_DIR);
        window.resize(1280, 960);
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        const QString study = m_dir.filePath("design.db");
        QString why;
        QVERIFY2(window.openStudy(study, true, &why), qPrintable(why));
        SessionPanel* panel = window.sessionPanel();

        // A bad design file: refused, the file and the field named.
        const QString bad = m_dir.filePath("bad.json");
        {
            QFile f(bad);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(R"({"protocol": "smoke", "layout": "paper", "preset": "paper",
                "humanHumanPartner": "keyboard", "subjects": 2, "order": "counterbalanced"})");
        }
        QVERIFY(!panel->loadDesign(bad));
        QVERIFY(!panel->design());
        QVERIFY2(panel->messageLabel()->text().contains(bad + ": humanHumanPartner: "),
                 qPrintable(panel->messageLabel()->text()));
        QVERIFY(!panel->nextSubjectButton()->isEnabled());

        // A good one: 2 subjects counterbalanced on the smoke protocol.
        app::StudyDesign d;
        d.name = "gui";
        d.protocol = "smoke";
        d.subjects = 2;
        d.order = app::ConditionOrder::Counterbalanced;
        d.seed = 5;
        const QString good = m_dir.filePath("good.json");
        app::saveStudyDesignFile(d, good);
        QVERIFY(panel->loadDesign(good));
        QVERIFY2(panel->designLabel()->text().contains("next: S01 (subject 1 of 2), order HA-HH"),
                 qPrintable(panel->designLabel()->text()));
        QVERIFY(panel->nextSubjectButton()->isEnabled());

        // S01 has a session already (set up by hand): the next is S02, human–human first.
        {
            app::StudyDatabase db(study);
            app::SubjectRecord s;
            s.code = "S01";
            s = db.addSubject(s);
            app::SessionRecord r;
            r.subjectId = s.id;
            db.createSession(r);
        }
        panel->reloadSubjects();
        QVERIFY2(panel->designLabel()->text().contains("next: S02 (subject 2 of 2), order HH-HA"),
                 qPrintable(panel->designLabel()->text()));
        QTest::mouseClick(panel->nextSubjectButton(), Qt::LeftButton);
        QCOMPARE(panel->subjectBox()->currentText(), QString("S02"));
        QCOMPARE(panel->protocolBox()->currentData().toString(), QString("smoke"));
        QCOMPARE(panel->seedBox()->value(), 6);
        QCOMPARE(panel->request().humanHumanPlacement, QString("before"));

        SessionHost* host = window.sessionHost();
        QSignalSpy finished(host, &SessionHost::sessionFinished);
        QTest::mouseClick(panel->startButton(), Qt::LeftButton);
        QVERIFY(finished.wait(90000));
        const auto outcome = finished.first().first().value<app::SessionOutcome>();
        QVERIFY2(outcome.completed, qPrintable(outcome.message));
        QVERIFY2(panel->designLabel()->text().contains("every subject of the design has a session"),
                 qPrintable(panel->designLabel()->text()));

        app::StudyDatabase db(study);
        QCOMPARE(db.metaValue(app::subjectOrderKey("S02")).value_or(""), QString("HH-HA"));
        const auto session = db.session(outcome.sessionId);
        QVERIFY(session);
        QCOMPARE(app::parseProtocol(session->protocolJson.toUtf8(), "session").humanHumanPlacement,
                 app::HumanHumanPlacement::Before);
        // The human–human trials were played in block 0, before its tests.
        QSqlQuery q(db.connection());
        QVERIFY(q.exec(QStringLiteral("SELECT group_concat(phase, ',') FROM (SELECT phase FROM "
                                      "episodes WHERE session_id = %1 AND block = 0 ORDER BY seq)")
                           .arg(outcome.sessionId)));
        QVERIFY(q.next());
        QCOMPARE(q.value(0).toString(), QString("human-human,human-human,test,test"));
    }
};

QTEST_MAIN(TestStudyDesignGui)
#include "test_study_design_gui.moc"
