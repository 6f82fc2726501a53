// What the subject's window says (app/participant_guide.h), from the session
// plan: the prompts of exp1-like, exp2-like (human–human trials after) and
// pre/post (human–human trials before and after) protocols, stage by stage,
// a resumed plan's block counts, and the learning timer's words.

#include "cotilt/app/participant_guide.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/session_plan.h"

#include "support/protocol_support.h"

#include <QtTest>

using namespace cotilt::app;

namespace {

using cotilt::testing::block;
using cotilt::testing::exp1Like;

// Every stage's prompt in order, from before the first to after the last,
// as "now | next".
QStringList prompts(const SessionPlan& plan, int blocks) {
    QStringList out;
    for (int i = -1; i <= static_cast<int>(plan.size()); ++i) {
        const ParticipantPrompt p = participantPrompt(plan, i, blocks);
        out << p.now + " | " + p.next;
    }
    return out;
}

} // namespace

class TestParticipantGuide : public QObject {
    Q_OBJECT
private slots:
    void exp1LikeTellsEachNextStageAndCountsBlocks() {
        const Protocol p = exp1Like();
        const SessionPlan plan(p, 7);
        const QStringList expected = {
            "Get ready | Next: 10 test games — before training",
            "Test games — before training | Next: training with the robot — block 1 of 2",
            "One moment, please | Next: training with the robot — block 1 of 2",
            "Training with the robot — block 1 of 2 | Next: the robot learns from your games",
            "The robot is learning | Next: 10 test games — block 1 of 2",
            "Test games — block 1 of 2 | Next: training with the robot — block 2 of 2",
            "One moment, please | Next: training with the robot — block 2 of 2",
            "Training with the robot — block 2 of 2 | Next: the robot learns from your games",
            "The robot is learning | Next: 10 test games — block 2 of 2",
            "Test games — block 2 of 2 | This is the last part of the session",
            "One moment, please | ",
            "Thank you — the session is over | ",
        };
        QCOMPARE(prompts(plan, static_cast<int>(p.blocks.size())), expected);
    }

    void exp2LikeEndsWithTheGamesWithTheExpert() {
        Protocol p = exp1Like();
        p.name = "exp2-like";
        p.blocks[1].testTrials = 0;
        p.blocks[2].testTrials = 3;
        p.blocks[2].probeTrials = 5;
        p.humanHumanTrials = 1;
        p.humanHumanPlacement = HumanHumanPlacement::After;
        const SessionPlan plan(p, 7);
        const QStringList expected = {
            "Get ready | Next: 10 test games — before training",
            "Test games — before training | Next: training with the robot — block 1 of 2",
            "One moment, please | Next: training with the robot — block 1 of 2",
            "Training with the robot — block 1 of 2 | Next: the robot learns from your games",
            "The robot is learning | Next: training with the robot — block 2 of 2",
            "One moment, please | Next: training with the robot — block 2 of 2",
            "Training with the robot — block 2 of 2 | Next: the robot learns from your games",
            "The robot is learning | Next: 3 test games — block 2 of 2",
            "Test games — block 2 of 2 | Next: the robot plays a few games on its own",
            "The robot plays a few games on its own — please wait | Next: 1 game with the expert",
            "One moment, please | Next: 1 game with the expert",
            "Games with the expert | This is the last part of the session",
            "Thank you — the session is over | ",
        };
        QCOMPARE(prompts(plan, static_cast<int>(p.blocks.size())), expected);
    }

    void prePostHasTheExpertFirstAndLast() {
        Protocol p = exp1Like();
        p.blocks.pop_back(); // block 0 and one training block
        p.humanHumanTrials = 10;
        p.humanHumanPlacement = HumanHumanPlacement::Both;
        const SessionPlan plan(p, 7);
        const QStringList expected = {
            "Get ready | Next: 10 games with the expert",
            "Games with the expert | Next: 10 test games — before training",
            "Test games — before training | Next: training with the robot — block 1 of 1",
            "One moment, please | Next: training with the robot — block 1 of 1",
            "Training with the robot — block 1 of 1 | Next: the robot learns from your games",
            "The robot is learning | Next: 10 test games — block 1 of 1",
            "Test games — block 1 of 1 | Next: 10 games with the expert",
            "One moment, please | Next: 10 games with the expert",
            "Games with the expert | This is the last part of the session",
            "Thank you — the session is over | ",
        };
        QCOMPARE(prompts(plan, static_cast<int>(p.blocks.size())), expected);
        QCOMPARE(humanHumanPartnerWords(), QString("the expert"));
    }

    void aResumedPlanKeepsTheProtocolsBlockCount() {
        const Protocol p = exp1Like();
        const SessionPlan plan(p, 7, 2); // resumed at block 2
        const ParticipantPrompt first = participantPrompt(plan, 0, 3);
        QCOMPARE(first.now, QString("Training with the robot — block 2 of 2"));
        QCOMPARE(first.next, QString("Next: the robot learns from your games"));
        QCOMPARE(participantPrompt(plan, -1, 3).next,
                 QString("Next: training with the robot — block 2 of 2"));
    }

    void learningTimerCountsAndShowsTheTimeLeft() {
        QCOMPARE(clockText(0), QString("0:00"));
        QCOMPARE(clockText(23.9), QString("0:23"));
        QCOMPARE(clockText(-4), QString("0:00"));
        QCOMPARE(clockText(3725), QString("1:02:05"));
        QCOMPARE(learningText(23.4), QString("The robot is learning — 0:23"));
        QCOMPARE(learningText(83.4, 39.2),
                 QString("The robot is learning — 1:23 (about 0:40 left)"));
        QCOMPARE(learningText(5, 0), QString("The robot is learning — 0:05 (about 0:00 left)"));
    }
};

QTEST_GUILESS_MAIN(TestParticipantGuide)
#include "test_participant_guide.moc"
