// Protocol files: the shipped ones load with the paper's totals, and every
// kind of mistake in a protocol file is refused with a message naming the
// file, the field and what was wrong.

#include "cotilt/app/protocol.h"

#include <QTemporaryDir>
#include <QtTest>

using namespace cotilt::app;

namespace {

// A valid protocol to mutate in the invalid cases.
QByteArray validJson() {
    return R"({
  "name": "t",
  "schedule": "offline",
  "blocks": [
    {"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 3},
    {"interactionSteps": 10, "offlineUpdates": 5, "testTrials": 2, "randomAgent": true},
    {"interactionSteps": 10, "offlineUpdates": 5, "testTrials": 2}
  ]
})";
}

QString errorOf(const QByteArray& json, const QString& source = QStringLiteral("p.json")) {
    try {
        parseProtocol(json, source);
    } catch (const ProtocolError& e) {
        return QString::fromUtf8(e.what());
    }
    return QString();
}

} // namespace

class TestProtocol : public QObject {
    Q_OBJECT
private slots:
    void shippedProtocolsHaveTheirTotals_data();
    void shippedProtocolsHaveTheirTotals();
    void exp1MatchesThePaper();
    void exp2TestsOnlyAtBlockZeroAndTheLastBlock();
    void shippedNamesAreListed();
    void invalidFilesNameTheFieldAndTheProblem_data();
    void invalidFilesNameTheFieldAndTheProblem();
    void malformedJsonGivesLineAndOffset();
    void toJsonRoundTrips();
    void unknownShippedNameListsTheShippedOnes();
    void missingFileNamesThePath();
};

void TestProtocol::shippedProtocolsHaveTheirTotals_data() {
    QTest::addColumn<QString>("name");
    QTest::addColumn<int>("steps");
    QTest::addColumn<qlonglong>("updates");
    QTest::addColumn<int>("tests");
    QTest::addColumn<int>("testsAfterBlockZero");
    QTest::addColumn<int>("humanHuman");
    QTest::addColumn<int>("blocks");
    QTest::newRow("exp1") << "exp1" << 3500 << 140000LL << 80 << 70 << 0 << 8;
    QTest::newRow("exp2") << "exp2" << 3000 << 60000LL << 20 << 10 << 10 << 7;
    QTest::newRow("concurrent") << "concurrent" << 3500 << 140000LL << 80 << 70 << 0 << 8;
    QTest::newRow("smoke") << "smoke" << 50 << 300LL << 4 << 2 << 2 << 2;
}

void TestProtocol::shippedProtocolsHaveTheirTotals() {
    QFETCH(QString, name);
    const Protocol p = loadProtocol(name, QStringLiteral(COTILT_RESOURCES_DIR));
    QCOMPARE(p.name, name);
    QTEST(p.totalInteractionSteps(), "steps");
    QTEST(p.totalUpdates(), "updates");
    QTEST(p.totalTestTrials(), "tests");
    QTEST(p.totalTestTrialsAfterBlockZero(), "testsAfterBlockZero");
    QTEST(p.humanHumanTrials, "humanHuman");
    QTEST(int(p.blocks.size()), "blocks");
    // Block 0 is the test before learning, with a random agent; the first
    // training block acts at random too (docs/task.md).
    QCOMPARE(p.blocks[0].interactionSteps, 0);
    QVERIFY(p.blocks[0].randomAgent);
    QCOMPARE(p.firstTrainingBlock(), 1);
    QVERIFY(p.blocks[1].randomAgent);
    for (size_t i = 2; i < p.blocks.size(); ++i)
        QVERIFY(!p.blocks[i].randomAgent);
    QCOMPARE(p.episodeStepCap, 200);
}

void TestProtocol::exp1MatchesThePaper() {
    const Protocol p = loadProtocol(QStringLiteral("exp1"), QStringLiteral(COTILT_RESOURCES_DIR));
    QCOMPARE(p.schedule, Schedule::Offline);
    QCOMPARE(p.totalOfflineUpdates(), 140000LL);
    for (size_t i = 1; i < p.blocks.size(); ++i) {
        QCOMPARE(p.blocks[i].interactionSteps, 500);
        QCOMPARE(p.blocks[i].offlineUpdates, 20000);
        QCOMPARE(p.blocks[i].testTrials, 10);
    }
    QCOMPARE(p.cumulativeInteractionSteps(0), 0);
    QCOMPARE(p.cumulativeInteractionSteps(3), 1500);
    QCOMPARE(p.lastTestBlock(), 7);

    const Protocol c =
        loadProtocol(QStringLiteral("concurrent"), QStringLiteral(COTILT_RESOURCES_DIR));
    QCOMPARE(c.schedule, Schedule::Concurrent);
    QCOMPARE(c.updatesPerStep, 40.0);
    QCOMPARE(c.totalOfflineUpdates(), 0LL);
    // Tests at the same points as exp1.
    QCOMPARE(c.blocks.size(), p.blocks.size());
    for (size_t i = 0; i < p.blocks.size(); ++i) {
        QCOMPARE(c.blocks[i].testTrials, p.blocks[i].testTrials);
        QCOMPARE(c.blocks[i].interactionSteps, p.blocks[i].interactionSteps);
    }
}

void TestProtocol::exp2TestsOnlyAtBlockZeroAndTheLastBlock() {
    const Protocol p = loadProtocol(QStringLiteral("exp2"), QStringLiteral(COTILT_RESOURCES_DIR));
    QCOMPARE(p.blocks[0].testTrials, 10);
    for (size_t i = 1; i + 1 < p.blocks.size(); ++i) {
        QCOMPARE(p.blocks[i].testTrials, 0);
        QCOMPARE(p.blocks[i].offlineUpdates, 10000);
    }
    QCOMPARE(p.blocks.back().testTrials, 10);
    QCOMPARE(p.lastTestBlock(), 6);
}

void TestProtocol::shippedNamesAreListed() {
    QCOMPARE(shippedProtocolNames(QStringLiteral(COTILT_RESOURCES_DIR)),
             QStringList({"concurrent", "exp1", "exp2", "smoke"}));
}

void TestProtocol::invalidFilesNameTheFieldAndTheProblem_data() {
    QTest::addColumn<QByteArray>("json");
    QTest::addColumn<QString>("expected");
    auto replaced = [](const char* from, const char* to) {
        QByteArray j = validJson();
        Q_ASSERT(j.contains(from));
        j.replace(from, to);
        return j;
    };
    QTest::newRow("negative updates")
        << replaced(R"("interactionSteps": 10, "offlineUpdates": 5, "testTrials": 2})",
                    R"("interactionSteps": 10, "offlineUpdates": -5, "testTrials": 2})")
        << "p.json: blocks[2].offlineUpdates: must be ≥ 0 (got -5)";
    QTest::newRow("negative tests") << replaced(R"("testTrials": 3)", R"("testTrials": -1)")
                                    << "p.json: blocks[0].testTrials: must be ≥ 0 (got -1)";
    QTest::newRow("unknown schedule") << replaced(R"("offline")", R"("offlne")")
                                      << "p.json: schedule: unknown schedule \"offlne\" (use "
                                         "\"offline\" or \"concurrent\")";
    QTest::newRow("missing name") << replaced(R"("name": "t",)", "")
                                  << "p.json: name: missing (required)";
    QTest::newRow("missing testTrials")
        << replaced(R"(, "testTrials": 2, "randomAgent": true)", R"(, "randomAgent": true)")
        << "p.json: blocks[1].testTrials: missing (required)";
    QTest::newRow("string for a count")
        << replaced(R"("testTrials": 3)", R"("testTrials": "3")")
        << "p.json: blocks[0].testTrials: must be an integer (got the string \"3\")";
    QTest::newRow("fraction for a count")
        << replaced(R"("testTrials": 3)", R"("testTrials": 2.5)")
        << "p.json: blocks[0].testTrials: must be an integer (got 2.5)";
    QTest::newRow("number for a flag")
        << replaced(R"("randomAgent": true)", R"("randomAgent": 1)")
        << "p.json: blocks[1].randomAgent: must be true or false (got 1)";
    QTest::newRow("blocks not an array")
        << QByteArray(R"({"name": "t", "schedule": "offline", "blocks": {}})")
        << "p.json: blocks: must be an array of blocks (got an object)";
    QTest::newRow("no blocks") << QByteArray(
                                      R"({"name": "t", "schedule": "offline", "blocks": []})")
                               << "p.json: blocks: no blocks: a protocol needs block 0 (the test "
                                  "before learning) and at least one training block";
    QTest::newRow("only block 0")
        << QByteArray(R"({"name": "t", "schedule": "offline", "blocks": [)"
                      R"({"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 3}]})")
        << "p.json: blocks: no training block: after block 0 at least one block needs "
           "interactionSteps > 0";
    QTest::newRow("block 0 interacts")
        << replaced(R"({"interactionSteps": 0,)", R"({"interactionSteps": 100,)")
        << "p.json: blocks[0].interactionSteps: must be 0: block 0 is the test before any "
           "learning (got 100)";
    QTest::newRow("block 0 not random")
        << replaced(R"("testTrials": 3})", R"("testTrials": 3, "randomAgent": false})")
        << "p.json: blocks[0].randomAgent: must be true: in block 0 the agent has no policy yet "
           "and acts at random (got false)";
    QTest::newRow("concurrent without ratio")
        << replaced(R"("offline")", R"("concurrent")")
        << "p.json: updatesPerStep: missing (required by the concurrent schedule)";
    QTest::newRow("concurrent with zero ratio")
        << replaced(R"("schedule": "offline")", R"("schedule": "concurrent", "updatesPerStep": 0)")
        << "p.json: updatesPerStep: must be > 0 for the concurrent schedule (got 0)";
    QTest::newRow("ratio with offline schedule")
        << replaced(R"("schedule": "offline")", R"("schedule": "offline", "updatesPerStep": 40)")
        << "p.json: updatesPerStep: only the concurrent schedule uses it (got 40 with schedule "
           "\"offline\")";
    QTest::newRow("unknown top-level key (typo)")
        << replaced(R"("name": "t",)", R"("name": "t", "humanHumanTrails": 10,)")
        << "p.json: humanHumanTrails: unknown key (known keys: blocks, description, "
           "episodeStepCap, humanHumanPlacement, humanHumanTrials, name, probePartner, schedule, "
           "updatesPerStep)";
    QTest::newRow("unknown block key (typo)")
        << replaced(R"("testTrials": 2})", R"("testTrials": 2, "offlineUpdate": 5})")
        << "p.json: blocks[2].offlineUpdate: unknown key (known keys: interactionSteps, "
           "offlineUpdates, probeTrials, randomAgent, testTrials)";
    QTest::newRow("zero step cap")
        << replaced(R"("name": "t",)", R"("name": "t", "episodeStepCap": 0,)")
        << "p.json: episodeStepCap: must be ≥ 1 (got 0)";
    QTest::newRow("top level array")
        << QByteArray("[1, 2]") << "p.json: the top level must be a JSON object";
}

void TestProtocol::invalidFilesNameTheFieldAndTheProblem() {
    QFETCH(QByteArray, json);
    QFETCH(QString, expected);
    QCOMPARE(errorOf(json), expected);
}

void TestProtocol::malformedJsonGivesLineAndOffset() {
    // A missing comma at the start of line 3.
    const QByteArray json = "{\n  \"name\": \"t\"\n  \"schedule\": \"offline\"\n}";
    const QString error = errorOf(json, QStringLiteral("bad.json"));
    QVERIFY2(error.startsWith(QStringLiteral("bad.json: malformed JSON at line 3, column ")),
             qPrintable(error));
    QVERIFY2(error.contains(QStringLiteral("(offset ")), qPrintable(error));
}

void TestProtocol::toJsonRoundTrips() {
    for (const QString& name : shippedProtocolNames(QStringLiteral(COTILT_RESOURCES_DIR))) {
        const Protocol p = loadProtocol(name, QStringLiteral(COTILT_RESOURCES_DIR));
        const Protocol q = parseProtocol(p.toJson(), name + QStringLiteral(" (round trip)"));
        QCOMPARE(q.name, p.name);
        QCOMPARE(q.description, p.description);
        QCOMPARE(q.schedule, p.schedule);
        QCOMPARE(q.updatesPerStep, p.updatesPerStep);
        QCOMPARE(q.humanHumanTrials, p.humanHumanTrials);
        QCOMPARE(q.humanHumanPlacement, p.humanHumanPlacement);
        QCOMPARE(q.probePartner, p.probePartner);
        QCOMPARE(q.blocks.size(), p.blocks.size());
        for (size_t i = 0; i < p.blocks.size(); ++i) {
            QCOMPARE(q.blocks[i].interactionSteps, p.blocks[i].interactionSteps);
            QCOMPARE(q.blocks[i].offlineUpdates, p.blocks[i].offlineUpdates);
            QCOMPARE(q.blocks[i].testTrials, p.blocks[i].testTrials);
            QCOMPARE(q.blocks[i].probeTrials, p.blocks[i].probeTrials);
            QCOMPARE(q.blocks[i].randomAgent, p.blocks[i].randomAgent);
        }
    }
}

void TestProtocol::unknownShippedNameListsTheShippedOnes() {
    try {
        loadProtocol(QStringLiteral("exp3"), QStringLiteral(COTILT_RESOURCES_DIR));
        QFAIL("exp3 loaded");
    } catch (const ProtocolError& e) {
        QCOMPARE(QString::fromUtf8(e.what()),
                 QStringLiteral("exp3: no such protocol file, and not a shipped protocol "
                                "(shipped: concurrent, exp1, exp2, smoke)"));
    }
}

void TestProtocol::missingFileNamesThePath() {
    QTemporaryDir dir;
    const QString path = dir.filePath(QStringLiteral("nope.json"));
    try {
        loadProtocol(path, QStringLiteral(COTILT_RESOURCES_DIR));
        QFAIL("a missing file loaded");
    } catch (const ProtocolError& e) {
        QVERIFY2(QString::fromUtf8(e.what()).startsWith(path + QStringLiteral(": cannot read")),
                 e.what());
    }
}

QTEST_GUILESS_MAIN(TestProtocol)
#include "test_protocol.moc"
