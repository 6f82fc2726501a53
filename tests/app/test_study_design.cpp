// Study designs (issue 11): the balanced Latin square, the order each subject
// gets, the protocol's human–human placement, and every kind of mistake in a
// design file refused naming the file and the field.

#include "cotilt/app/protocol.h"
#include "cotilt/app/study_design.h"

#include <QTemporaryDir>
#include <QtTest>

#include <map>
#include <set>

using namespace cotilt::app;

namespace {

QByteArray validDesign() {
    return R"({
  "name": "pilot",
  "protocol": "smoke",
  "layout": "paper",
  "preset": "paper",
  "humanHumanPartner": "simulated-expert",
  "subjects": 10,
  "order": "counterbalanced",
  "seed": 7
})";
}

QString designError(const QByteArray& json) {
    try {
        parseStudyDesign(json, QStringLiteral("d.json"));
    } catch (const StudyDesignError& e) {
        return QString::fromUtf8(e.what());
    }
    return QString();
}

Protocol withHumanHuman(HumanHumanPlacement placement, int trials = 2) {
    Protocol p = loadProtocol(QStringLiteral("smoke"), QStringLiteral(COTILT_RESOURCES_DIR));
    p.humanHumanTrials = trials;
    p.humanHumanPlacement = placement;
    return p;
}

} // namespace

class TestStudyDesign : public QObject {
    Q_OBJECT
private slots:
    void williamsSquareIsBalanced_data() {
        QTest::addColumn<int>("n");
        for (int n = 1; n <= 8; ++n)
            QTest::newRow(qPrintable(QStringLiteral("n=%1").arg(n))) << n;
    }
    void williamsSquareIsBalanced() {
        QFETCH(int, n);
        const auto rows = williamsSquare(n);
        const int expectedRows = (n % 2 == 1 && n > 1) ? 2 * n : n;
        QCOMPARE(static_cast<int>(rows.size()), expectedRows);
        std::map<std::pair<int, int>, int> inPosition; // (condition, position) -> rows
        std::map<std::pair<int, int>, int> adjacent;   // (first, second) -> rows
        for (const auto& row : rows) {
            QCOMPARE(static_cast<int>(row.size()), n);
            QCOMPARE(static_cast<int>(std::set<int>(row.begin(), row.end()).size()), n);
            for (int pos = 0; pos < n; ++pos) {
                QVERIFY(row[pos] >= 0 && row[pos] < n);
                ++inPosition[{row[pos], pos}];
                if (pos + 1 < n)
                    ++adjacent[{row[pos], row[pos + 1]}];
            }
        }
        const int perPosition = expectedRows / n;
        for (int c = 0; c < n; ++c)
            for (int pos = 0; pos < n; ++pos)
                QCOMPARE(inPosition[std::pair(c, pos)], perPosition);
        // Every ordered pair of distinct conditions adjacent equally often:
        // once for even n, twice (the square and its mirror) for odd n.
        const int perPair = n % 2 == 0 ? 1 : 2;
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b)
                if (a != b)
                    QCOMPARE(adjacent[std::pair(a, b)], perPair);
    }

    void twoConditionsAreABandBA() {
        const auto rows = williamsSquare(2);
        QCOMPARE(rows, (std::vector<std::vector<int>>{{0, 1}, {1, 0}}));
    }

    void counterbalancedSubjectsTakeTheRowsInTurn() {
        const StudyDesign d = parseStudyDesign(validDesign(), QStringLiteral("d.json"));
        const Protocol p = withHumanHuman(HumanHumanPlacement::After);
        int humanHumanFirst = 0;
        for (int k = 0; k < d.subjects; ++k) {
            const SubjectDesign s = subjectDesign(d, p, k, QStringLiteral("d.json"));
            QCOMPARE(orderLabel(s.order),
                     k % 2 == 0 ? QStringLiteral("HA-HH") : QStringLiteral("HH-HA"));
            QCOMPARE(s.protocol.humanHumanPlacement,
                     k % 2 == 0 ? HumanHumanPlacement::After : HumanHumanPlacement::Before);
            QCOMPARE(s.protocol.humanHumanTrials, p.humanHumanTrials);
            humanHumanFirst += s.order.front() == Condition::HumanHuman ? 1 : 0;
        }
        QCOMPARE(humanHumanFirst, 5);
    }

    void fixedKeepsTheProtocolsOrder() {
        StudyDesign d = parseStudyDesign(validDesign(), QStringLiteral("d.json"));
        d.order = ConditionOrder::Fixed;
        for (auto [placement, label] : {std::pair{HumanHumanPlacement::After, "HA-HH"},
                                        std::pair{HumanHumanPlacement::Before, "HH-HA"},
                                        std::pair{HumanHumanPlacement::Both, "HH-HA-HH"}}) {
            for (int k = 0; k < 3; ++k) {
                const SubjectDesign s =
                    subjectDesign(d, withHumanHuman(placement), k, QStringLiteral("d.json"));
                QCOMPARE(orderLabel(s.order), QString::fromLatin1(label));
                QCOMPARE(s.protocol.humanHumanPlacement, placement);
            }
        }
        QCOMPARE(orderLabel(subjectDesign(d, withHumanHuman(HumanHumanPlacement::After, 0), 0,
                                          QStringLiteral("d.json"))
                                .order),
                 QStringLiteral("HA"));
    }

    void alternatingReversesEverySecondSubject() {
        StudyDesign d = parseStudyDesign(validDesign(), QStringLiteral("d.json"));
        d.order = ConditionOrder::Alternating;
        const Protocol before = withHumanHuman(HumanHumanPlacement::Before);
        QCOMPARE(orderLabel(subjectDesign(d, before, 0, "d.json").order), QStringLiteral("HH-HA"));
        QCOMPARE(orderLabel(subjectDesign(d, before, 1, "d.json").order), QStringLiteral("HA-HH"));
        QCOMPARE(orderLabel(subjectDesign(d, before, 2, "d.json").order), QStringLiteral("HH-HA"));
    }

    void ordersAProtocolCannotTakeAreRefused() {
        const StudyDesign d = parseStudyDesign(validDesign(), QStringLiteral("d.json"));
        try {
            subjectDesign(d, withHumanHuman(HumanHumanPlacement::Both), 0, "d.json");
            QFAIL("a pre/post protocol was counterbalanced");
        } catch (const StudyDesignError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).startsWith("d.json: order: \"counterbalanced\": "),
                     e.what());
            QVERIFY2(QString::fromUtf8(e.what()).contains("pre/post"), e.what());
        }
        try {
            subjectDesign(d, withHumanHuman(HumanHumanPlacement::After, 0), 0, "d.json");
            QFAIL("a protocol without human-human trials was counterbalanced");
        } catch (const StudyDesignError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).contains("d.json: order: ") &&
                         QString::fromUtf8(e.what()).contains("no human–human trials"),
                     e.what());
        }
    }

    void parsesAndRoundTrips() {
        const StudyDesign d = parseStudyDesign(validDesign(), QStringLiteral("d.json"));
        QCOMPARE(d.name, QStringLiteral("pilot"));
        QCOMPARE(d.protocol, QStringLiteral("smoke"));
        QCOMPARE(d.subjects, 10);
        QCOMPARE(d.order, ConditionOrder::Counterbalanced);
        QCOMPARE(d.seed, quint64(7));
        QTemporaryDir dir;
        const QString path = dir.filePath(QStringLiteral("design.json"));
        saveStudyDesignFile(d, path);
        const StudyDesign back = loadStudyDesignFile(path);
        QVERIFY(back == d);
        QCOMPARE(back.baseDir, dir.path());
    }

    void everyHumanHumanPartnerIsAccepted() {
        QCOMPARE(designHumanHumanPartners(),
                 QStringList({"simulated-expert", "keyboard-ad", "gamepad", "mocap-expert"}));
        for (const QString& partner : designHumanHumanPartners()) {
            QByteArray json = validDesign();
            json.replace(R"("simulated-expert")", ('"' + partner + '"').toUtf8());
            const StudyDesign d = parseStudyDesign(json, QStringLiteral("d.json"));
            QCOMPARE(d.humanHumanPartner, partner);
            QCOMPARE(parseStudyDesign(d.toJson(), QStringLiteral("again")).humanHumanPartner,
                     partner);
        }
    }

    void relativeProtocolFilesAreTheDesignFoldersOwn() {
        QTemporaryDir dir;
        QFile::copy(QStringLiteral(COTILT_RESOURCES_DIR "/protocols/smoke.json"),
                    dir.filePath(QStringLiteral("mine.json")));
        QByteArray json = validDesign();
        json.replace(R"("protocol": "smoke")", R"("protocol": "mine.json")");
        const StudyDesign d = parseStudyDesign(json, QStringLiteral("d.json"), dir.path());
        QCOMPARE(designProtocol(d, QStringLiteral(COTILT_RESOURCES_DIR), "d.json").name,
                 QStringLiteral("smoke"));
        json.replace(R"("protocol": "mine.json")", R"("protocol": "missing.json")");
        try {
            designProtocol(parseStudyDesign(json, "d.json", dir.path()), COTILT_RESOURCES_DIR,
                           "d.json");
            QFAIL("a missing protocol file was accepted");
        } catch (const StudyDesignError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).startsWith("d.json: protocol: "), e.what());
            QVERIFY2(QString::fromUtf8(e.what()).contains("missing.json"), e.what());
        }
    }

    void badFilesNameTheField_data() {
        QTest::addColumn<QByteArray>("json");
        QTest::addColumn<QString>("expected");
        auto replaced = [](const char* from, const char* to) {
            QByteArray j = validDesign();
            Q_ASSERT(j.contains(from));
            j.replace(from, to);
            return j;
        };
        QTest::newRow("partner") << replaced(R"("simulated-expert")", R"("keyboard")")
                                 << "d.json: humanHumanPartner: \"keyboard\" is not a partner";
        QTest::newRow("order") << replaced(R"("counterbalanced")", R"("random")")
                               << "d.json: order: unknown order \"random\"";
        QTest::newRow("subjects zero") << replaced(R"("subjects": 10)", R"("subjects": 0)")
                                       << "d.json: subjects: must be ≥ 1 (got 0)";
        QTest::newRow("subjects text") << replaced(R"("subjects": 10)", R"("subjects": "10")")
                                       << "d.json: subjects: must be an integer";
        QTest::newRow("preset") << replaced(R"("preset": "paper")", R"("preset": "fast")")
                                << "d.json: preset: \"fast\" is not an agent preset";
        QTest::newRow("protocol missing")
            << replaced(R"("protocol": "smoke",)", "") << "d.json: protocol: missing (required)";
        QTest::newRow("layout empty") << replaced(R"("layout": "paper")", R"("layout": " ")")
                                      << "d.json: layout: must not be empty";
        QTest::newRow("seed negative")
            << replaced(R"("seed": 7)", R"("seed": -1)") << "d.json: seed: must be ≥ 0";
        QTest::newRow("unknown key") << replaced(R"("seed": 7)", R"("seed": 7, "conditions": 2)")
                                     << "d.json: conditions: unknown key (known keys: ";
        QTest::newRow("duplicate key")
            << replaced(R"("subjects": 10,)", R"("subjects": 10, "subjects": 4,)")
            << "d.json: subjects: the key appears twice in its object";
        QTest::newRow("malformed")
            << QByteArray(R"({"protocol": )") << "d.json: malformed JSON at line 1";
    }
    void badFilesNameTheField() {
        QFETCH(QByteArray, json);
        QFETCH(QString, expected);
        const QString error = designError(json);
        QVERIFY2(error.startsWith(expected), qPrintable(error));
    }

    void protocolPlacementIsReadAndRefused() {
        QByteArray json = loadProtocol(QStringLiteral("smoke"), COTILT_RESOURCES_DIR).toJson();
        QVERIFY(!json.contains("humanHumanPlacement")); // the default is not written
        Protocol p = parseProtocol(json, "smoke");
        QCOMPARE(p.humanHumanPlacement, HumanHumanPlacement::After);
        p.humanHumanPlacement = HumanHumanPlacement::Both;
        const Protocol back = parseProtocol(p.toJson(), "p.json");
        QCOMPARE(back.humanHumanPlacement, HumanHumanPlacement::Both);
        QVERIFY(back.humanHumanBefore() && back.humanHumanAfter());
        QByteArray bad = p.toJson();
        bad.replace(R"("both")", R"("during")");
        try {
            parseProtocol(bad, "p.json");
            QFAIL("an unknown placement was accepted");
        } catch (const ProtocolError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).startsWith(
                         "p.json: humanHumanPlacement: unknown placement \"during\""),
                     e.what());
        }
        p.humanHumanTrials = 0;
        try {
            parseProtocol(p.toJson(), "p.json");
            QFAIL("a placement without trials was accepted");
        } catch (const ProtocolError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).startsWith("p.json: humanHumanPlacement: "),
                     e.what());
        }
    }
};

QTEST_GUILESS_MAIN(TestStudyDesign)
#include "test_study_design.moc"
