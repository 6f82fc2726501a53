// Statistics against values computed independently (Welch's t-test by hand
// with mpmath's regularised incomplete beta at 30 digits, the formula R's
// t.test uses), the undefined cases, the learning curve's x axis, and the
// comparison that the paper's figure (b) shows.

#include "cotilt/app/statistics.h"

#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

using namespace cotilt::app;

namespace {

bool close(double actual, double expected, double relative = 1e-10) {
    return std::fabs(actual - expected) <= relative * std::max(1.0, std::fabs(expected));
}

#define QCLOSE(actual, expected)                                                                   \
    QVERIFY2(close((actual), (expected)), qPrintable(QStringLiteral("%1 = %2, expected %3")        \
                                                         .arg(QStringLiteral(#actual))             \
                                                         .arg((actual), 0, 'g', 17)                \
                                                         .arg((expected), 0, 'g', 17)))

BlockScores block(int b, QVector<int> scores) {
    BlockScores s;
    s.block = b;
    s.scores = scores;
    for (int x : scores)
        s.reachedCount += x > 0 ? 1 : 0;
    return s;
}

Protocol exp1() {
    return loadProtocol(QStringLiteral("exp1"), QStringLiteral(COTILT_RESOURCES_DIR));
}

} // namespace

class TestStatistics : public QObject {
    Q_OBJECT
private slots:
    void descriptiveStatistics();
    void welchMatchesHandComputedValues();
    void welchWithOneConstantGroup();
    void undefinedCasesAreNaNNotNumbers();
    void zeroVarianceInBothGroups();
    void learningCurveIsAgainstCumulativeInteractionSteps();
    void comparisonUsesTheLastTestedBlockAndTheFirstTrainingBlock();
    void comparisonFromTheDatabaseSkipsInterruptedRows();
    void stepsUntilAScoreCountWhatTheLearnerWasGiven();
};

void TestStatistics::descriptiveStatistics() {
    const std::vector<double> a = {190, 185, 170, 199, 160, 181, 177, 192, 188, 175};
    QCLOSE(mean(a), 181.7);
    QCLOSE(sampleStd(a), 11.547486498993815);
    QCLOSE(standardError(a), 3.6516358586864113);
    const Summary s = summarize(QVector<int>{190, 185, 170, 199, 160, 181, 177, 192, 188, 175});
    QCOMPARE(s.n, 10);
    QCLOSE(s.mean, 181.7);
    QCLOSE(s.std, 11.547486498993815);
    QCLOSE(s.sem, 3.6516358586864113);
}

void TestStatistics::welchMatchesHandComputedValues() {
    // Unequal variances, the case Welch's test exists for.
    const QVector<int> humanAgent = {190, 185, 170, 199, 160, 181, 177, 192, 188, 175};
    const QVector<int> humanHuman = {195, 190, 198, 185, 199, 193, 188, 196, 194, 191};
    const WelchResult r = welchTTest(humanAgent, humanHuman);
    QVERIFY(r.valid);
    QVERIFY(!r.degenerate);
    QCLOSE(r.t, -2.8633359583635163);
    QCLOSE(r.df, 11.596854307684795);
    QCLOSE(r.p, 0.01470432654922917);

    // Unequal sizes: R, t.test(c(1,2,3,4), c(2,4,6,8,10)): t = -2.2514, df = 5.5208, p = 0.06913.
    const WelchResult small =
        welchTTest(std::vector<double>{1, 2, 3, 4}, std::vector<double>{2, 4, 6, 8, 10});
    QCLOSE(small.t, -2.2514363231593691);
    QCLOSE(small.df, 5.5207877461706783);
    QCLOSE(small.p, 0.069133593192392413);

    // Swapping the groups flips t and keeps df and p.
    const WelchResult swapped = welchTTest(humanHuman, humanAgent);
    QCLOSE(swapped.t, -r.t);
    QCLOSE(swapped.df, r.df);
    QCLOSE(swapped.p, r.p);
}

void TestStatistics::welchWithOneConstantGroup() {
    // All 200 in one condition: the test is still defined by the other's spread.
    const WelchResult r =
        welchTTest(std::vector<double>{200, 200, 200}, std::vector<double>{150, 170, 190, 180});
    QVERIFY(r.valid);
    QVERIFY(!r.degenerate);
    QCLOSE(r.t, 3.2204702407301595);
    QCLOSE(r.df, 3.0);
    QCLOSE(r.p, 0.048566856559801039);
}

void TestStatistics::undefinedCasesAreNaNNotNumbers() {
    QVERIFY(std::isnan(mean({})));
    const Summary one = summarize(std::vector<double>{150});
    QCOMPARE(one.n, 1);
    QCOMPARE(one.mean, 150.0);
    QVERIFY(std::isnan(one.std));
    QVERIFY(std::isnan(one.sem));
    const Summary none = summarize(std::vector<double>{});
    QCOMPARE(none.n, 0);
    QVERIFY(std::isnan(none.mean));

    const WelchResult r = welchTTest(std::vector<double>{150}, std::vector<double>{150, 160, 170});
    QVERIFY(!r.valid);
    QVERIFY(std::isnan(r.t) && std::isnan(r.df) && std::isnan(r.p));
    QVERIFY(!welchTTest(std::vector<double>{}, std::vector<double>{1, 2}).valid);
}

void TestStatistics::zeroVarianceInBothGroups() {
    // A subject who never reached the goal in either condition: no difference to find.
    const WelchResult same = welchTTest(QVector<int>{0, 0, 0}, QVector<int>{0, 0, 0, 0});
    QVERIFY(same.valid);
    QVERIFY(same.degenerate);
    QCOMPARE(same.t, 0.0);
    QCOMPARE(same.p, 1.0);
    QCOMPARE(same.df, 5.0);

    const WelchResult differ = welchTTest(QVector<int>{190, 190}, QVector<int>{0, 0, 0});
    QVERIFY(differ.degenerate);
    QVERIFY(std::isinf(differ.t) && differ.t > 0);
    QCOMPARE(differ.p, 0.0);
}

void TestStatistics::learningCurveIsAgainstCumulativeInteractionSteps() {
    const auto curve =
        learningCurve({block(7, {190, 180}), block(0, {0, 30, 0}), block(1, {100})}, exp1());
    QCOMPARE(curve.size(), size_t(3));
    QCOMPARE(curve[0].block, 0);
    QCOMPARE(curve[0].interactionSteps, 0);
    QCOMPARE(curve[0].test.n, 3);
    QCOMPARE(curve[0].test.mean, 10.0);
    QCLOSE(curve[0].test.std, std::sqrt(300.0));
    QCLOSE(curve[0].test.sem, 10.0);
    QCOMPARE(curve[1].interactionSteps, 500);
    QVERIFY(std::isnan(curve[1].test.sem)); // one score: no spread
    QCOMPARE(curve[2].block, 7);
    QCOMPARE(curve[2].interactionSteps, 3500);
    QCOMPARE(curve[2].test.mean, 185.0);
}

void TestStatistics::comparisonUsesTheLastTestedBlockAndTheFirstTrainingBlock() {
    const Protocol p = loadProtocol(QStringLiteral("exp2"), QStringLiteral(COTILT_RESOURCES_DIR));
    const QVector<BlockScores> tests = {
        block(0, {0, 0, 12}), block(6, {190, 185, 170, 199, 160, 181, 177, 192, 188, 175})};
    const QVector<BlockScores> humanHuman = {
        block(6, {195, 190, 198, 185, 199, 193, 188, 196, 194, 191})};
    const QVector<BlockScores> train = {block(1, {0, 150, 0, 0, 120, 0, 99}), block(2, {180, 170})};
    const SubjectComparison c = compareConditions(tests, humanHuman, train, p);
    QCOMPARE(c.lastBlock, 6);
    QCOMPARE(c.humanAgent.n, 10);
    QCLOSE(c.humanAgent.mean, 181.7);
    QCLOSE(c.humanAgent.sem, 3.6516358586864113);
    QCOMPARE(c.humanHuman.n, 10);
    QCLOSE(c.humanHuman.mean, 192.9);
    QCLOSE(c.test.p, 0.01470432654922917);
    QCOMPARE(c.firstBlockGoals, 3); // block 1, not block 2
}

void TestStatistics::comparisonFromTheDatabaseSkipsInterruptedRows() {
    QTemporaryDir dir;
    StudyDatabase db(dir.filePath(QStringLiteral("study.sqlite")));
    SubjectRecord subject;
    subject.code = QStringLiteral("S04");
    SessionRecord session;
    session.subjectId = db.addSubject(subject).id;
    session.protocolJson = QString::fromUtf8(
        loadProtocol(QStringLiteral("smoke"), QStringLiteral(COTILT_RESOURCES_DIR)).toJson());
    session.status = SessionStatus::Running;
    session = db.createSession(session);
    RecordBatch batch;
    qint64 seq = 0;
    auto add = [&](int attempt, int blockIndex, Phase phase, int score) {
        EpisodeRecord e;
        e.sessionId = session.id;
        e.attempt = attempt;
        e.seq = seq++;
        e.block = blockIndex;
        e.phase = phase;
        e.score = score;
        e.reached = score > 0;
        e.status = EpisodeStatus::Completed;
        batch.episodesFinished << e;
    };
    // Attempt 0 was killed during block 1: its block-1 rows are marked interrupted.
    add(0, 0, Phase::Test, 0);
    add(0, 0, Phase::Test, 20);
    add(0, 1, Phase::Train, 150);
    add(0, 1, Phase::Test, 10);
    add(0, 1, Phase::Test, 10);
    session.lastCompletedBlock = 0;
    batch.sessionStates << session;
    db.writeBatch(batch);
    db.beginResume(session.id);
    batch.clear();
    seq = 0;
    add(1, 1, Phase::Train, 170);
    add(1, 1, Phase::Train, 160);
    add(1, 1, Phase::Test, 180);
    add(1, 1, Phase::Test, 190);
    add(1, 1, Phase::HumanHuman, 195);
    add(1, 1, Phase::HumanHuman, 185);
    db.writeBatch(batch);

    const SubjectComparison c = compareSession(db, session.id);
    QCOMPARE(c.subjectCode, QStringLiteral("S04"));
    QCOMPARE(c.sessionId, session.id);
    QCOMPARE(c.humanAgent.n, 2);
    QCOMPARE(c.humanAgent.mean, 185.0); // not the interrupted attempt's 10s
    QCOMPARE(c.humanHuman.mean, 190.0);
    QCOMPARE(c.firstBlockGoals, 2);
    QVERIFY(c.test.valid);
    QCOMPARE(c.test.t, -1.0 * (190.0 - 185.0) / std::sqrt(50.0 / 2 + 50.0 / 2));
    QCOMPARE(c.test.df, 2.0);
}

void TestStatistics::stepsUntilAScoreCountWhatTheLearnerWasGiven() {
    // exp1: 500 training steps a block. Block 2 is the first at a mean >= 150.
    const auto curve = learningCurve(
        {block(0, {0, 20}), block(1, {100, 160}), block(2, {150, 170}), block(3, {200})}, exp1());
    QCOMPARE(stepsUntilTestMean(curve, 150.0), 1000);
    QCOMPARE(stepsUntilTestMean(curve, 130.0), 500); // block 1
    QCOMPARE(stepsUntilTestMean(curve, 0.0), 0);
    QCOMPARE(stepsUntilTestMean(curve, 201.0), -1);

    QVector<EpisodeRecord> episodes;
    auto add = [&](Phase phase, int b, int steps) {
        EpisodeRecord e;
        e.phase = phase;
        e.block = b;
        e.steps = steps;
        episodes.push_back(e);
    };
    add(Phase::Test, 0, 200);
    add(Phase::Test, 0, 181);
    add(Phase::Train, 1, 300);
    add(Phase::Train, 1, 200);
    add(Phase::Test, 1, 101);
    add(Phase::Test, 1, 41);
    add(Phase::Probe, 1, 77);
    add(Phase::Train, 2, 500);
    add(Phase::Test, 2, 51); // block 2's own tests come after its burst
    add(Phase::Train, 3, 500);
    add(Phase::HumanHuman, 4, 60);
    add(Phase::Train, 1, 120); // an interrupted attempt's, before a resume
    episodes.back().interrupted = true;
    QCOMPARE(learnedStepsUntilTestMean(curve, episodes, false, 150.0), qint64(1000));
    QCOMPARE(learnedStepsUntilTestMean(curve, episodes, true, 150.0),
             qint64(1000 + 200 + 181 + 101 + 41));
    QCOMPARE(learnedStepsUntilTestMean(curve, episodes, true, 0.0), qint64(0));
    QCOMPARE(learnedStepsUntilTestMean(curve, episodes, true, 201.0), qint64(-1));
}

QTEST_GUILESS_MAIN(TestStatistics)
#include "test_statistics.moc"
