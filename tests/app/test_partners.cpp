// Partners: the simulated person's profiles, its tele-operation law, reaction
// delay and practice; the expert; the random and keyboard partners.

#include "cotilt/app/keyboard_partner.h"
#include "cotilt/app/random_partner.h"
#include "cotilt/app/simulated_person.h"
#include "cotilt/sim/path.h"
#include "cotilt/sim/tray_world.h"
#include "support/session_support.h"

#include <QtTest>

#include <cmath>
#include <thread>

using namespace cotilt;
using namespace cotilt::app;
using cotilt::testing::paperLayout;

namespace {

PersonProfile noiseless(PersonProfile p) {
    p.motorNoiseRad = 0.0;
    return p;
}

// Runs one episode with `person` on y and a scripted path follower on x;
// returns the steps to the goal (or cap + 1 when not reached).
int stepsToGoal(sim::TrayWorld& world, Partner& person, int cap = 200) {
    sim::Observation obs = world.reset();
    sim::PathTracker tracker(world.layout());
    person.beginEpisode(obs);
    for (int t = 0; t < cap; ++t) {
        const sim::Vec2 target = tracker.update({obs.ballX, obs.ballY});
        const double x = sim::pathFollowingCommands(obs, target, world.layout()).rateCommandX;
        const double y = person.command(obs, t);
        const sim::StepResult r = world.step(x, y);
        obs = r.observation;
        if (r.goalReached) {
            person.endEpisode(true);
            return t + 1;
        }
    }
    person.endEpisode(false);
    return cap + 1;
}

} // namespace

class TestPartners : public QObject {
    Q_OBJECT
private slots:
    void profilesAreOrderedBySkill() {
        const auto novice = PersonProfile::named("novice");
        const auto inter = PersonProfile::named("intermediate");
        const auto expert = PersonProfile::named("expert");
        QVERIFY(novice && inter && expert);
        QVERIFY(!PersonProfile::named("superhuman"));
        QVERIFY(novice->motorNoiseRad > inter->motorNoiseRad);
        QVERIFY(inter->motorNoiseRad > expert->motorNoiseRad);
        QVERIFY(novice->reactionDelaySteps >= inter->reactionDelaySteps);
        QCOMPARE(inter->teleopGain, 5.0); // the lab code's P gain
        QCOMPARE(inter->teleopClip, 0.99);
        // The interpolation's ends are the named profiles' values.
        QCOMPARE(PersonProfile::interpolated(0.0).motorNoiseRad, novice->motorNoiseRad);
        QCOMPARE(PersonProfile::interpolated(1.0).motorNoiseRad, expert->motorNoiseRad);
    }

    void specParsesParametersAndNamesBadKeys() {
        QString why;
        auto p = PersonProfile::parse("novice:delay=3,noise=0.05,kp=1.25", &why);
        QVERIFY2(p, qPrintable(why));
        QCOMPARE(p->reactionDelaySteps, 3);
        QCOMPARE(p->motorNoiseRad, 0.05);
        QCOMPARE(p->positionGainPerS, 1.25);
        QCOMPARE(p->velocityGainPerS, PersonProfile::named("novice")->velocityGainPerS);

        p = PersonProfile::parse("delay=0", &why); // on top of intermediate
        QVERIFY(p);
        QCOMPARE(p->reactionDelaySteps, 0);
        QCOMPARE(p->maxSpeedMPerS, PersonProfile::named("intermediate")->maxSpeedMPerS);

        QVERIFY(!PersonProfile::parse("intermediate:wobble=2", &why));
        QVERIFY2(why.contains("wobble"), qPrintable(why));
        QVERIFY(!PersonProfile::parse("intermediate:noise=abc", &why));
        QVERIFY2(why.contains("noise"), qPrintable(why));
        QVERIFY(!PersonProfile::parse("intermediate:delay=1.5", &why));
        QVERIFY2(why.contains("delay"), qPrintable(why));
        QVERIFY(!PersonProfile::parse("wizard", &why));
        QVERIFY2(why.contains("wizard"), qPrintable(why));

        // A spec written by toSpec() reads back the same profile.
        const PersonProfile level = PersonProfile::interpolated(0.37);
        p = PersonProfile::parse("novice:" + level.toSpec(), &why);
        QVERIFY2(p, qPrintable(why));
        QCOMPARE(p->reactionDelaySteps, level.reactionDelaySteps);
        QVERIFY(std::abs(p->motorNoiseRad - level.motorNoiseRad) < 1e-5);
        auto l = PersonProfile::parse("level-0.37", &why);
        QVERIFY(l);
        QVERIFY(std::abs(l->positionGainPerS - level.positionGainPerS) < 1e-12);
    }

    void commandIsTheTeleoperationPLaw() {
        const sim::Layout layout = paperLayout();
        SimulatedPerson person(*PersonProfile::named("intermediate"), layout, TrayAxis::Y, 7);
        sim::Observation obs;
        obs.ballX = -0.11;
        obs.ballY = 0.11;
        person.beginEpisode(obs);
        for (int t = 0; t < 20; ++t) {
            obs.tiltY = 0.004 * t - 0.03;
            const double c = person.command(obs, t);
            const double expected =
                std::clamp(5.0 * (person.lastHandAngleRad() - obs.tiltY), -0.99, 0.99);
            QCOMPARE(c, expected);
            QVERIFY(std::abs(person.lastHandAngleRad()) <= layout.tiltLimitRad);
        }
    }

    void handSteersTheBallAlongItsAxisTowardTheWaypoint() {
        const sim::Layout layout = paperLayout();
        SimulatedPerson person(noiseless(*PersonProfile::named("expert")), layout, TrayAxis::Y, 1);
        sim::Observation obs;
        obs.ballX = 0.05; // right of the first waypoint (x = -0.09): tilt to send it to -x
        obs.ballY = 0.11;
        person.beginEpisode(obs);
        (void)person.command(obs, 0);
        QVERIFY(person.lastHandAngleRad() < 0); // a negative tilt about y accelerates towards -x
        obs.ballX = -0.16;
        person.beginEpisode(obs);
        (void)person.command(obs, 0);
        QVERIFY(person.lastHandAngleRad() > 0);
        // On the agent's axis the expert moves the ball along y: above the
        // target it tilts positive about x (towards -y).
        ExpertPartner expert(layout, 1);
        QCOMPARE(expert.axis(), TrayAxis::X);
        obs.ballX = -0.11;
        obs.ballY = 0.11;
        expert.beginEpisode(obs);
        QVERIFY(expert.command(obs, 0) > 0);
    }

    void reactionDelayShiftsTheResponse() {
        const sim::Layout layout = paperLayout();
        PersonProfile p0 = noiseless(*PersonProfile::named("intermediate"));
        p0.reactionDelaySteps = 0;
        PersonProfile p2 = p0;
        p2.reactionDelaySteps = 2;
        SimulatedPerson now(p0, layout, TrayAxis::Y, 1);
        SimulatedPerson late(p2, layout, TrayAxis::Y, 1);
        std::vector<sim::Observation> seq;
        for (int t = 0; t < 12; ++t) {
            sim::Observation o;
            o.ballX = -0.15 + 0.02 * t;
            o.ballY = 0.10 - 0.01 * t;
            o.ballVx = 0.01 * (t % 3);
            seq.push_back(o);
        }
        now.beginEpisode(seq[0]);
        late.beginEpisode(seq[0]);
        std::vector<double> handNow, handLate;
        for (int t = 0; t < 12; ++t) {
            now.command(seq[t], t);
            late.command(seq[t], t);
            handNow.push_back(now.lastHandAngleRad());
            handLate.push_back(late.lastHandAngleRad());
        }
        for (int t = 2; t < 12; ++t)
            QCOMPARE(handLate[t], handNow[t - 2]);
        QVERIFY(handNow[5] != handNow[3]); // the sequence does change the hand
    }

    void skillImprovesWithPracticeAndIsRestorable() {
        const sim::Layout layout = paperLayout();
        SimulatedPerson person(*PersonProfile::named("novice"), layout, TrayAxis::Y, 3);
        const double s0 = person.skill();
        QCOMPARE(s0, PersonProfile::named("novice")->initialSkill);
        for (int i = 0; i < 10; ++i)
            person.endEpisode(false);
        QCOMPARE(person.trialsCompleted(), 10);
        QVERIFY(person.skill() > s0);
        QVERIFY(person.skill() < 1.0);
        SimulatedPerson again(*PersonProfile::named("novice"), layout, TrayAxis::Y, 3);
        again.setTrialsCompleted(10);
        QCOMPARE(again.skill(), person.skill());
        // The expert partner of the human–human trials does not change.
        ExpertPartner expert(layout, 1);
        const double e = expert.skill();
        expert.endEpisode(true);
        QCOMPARE(expert.skill(), e);
    }

    void expertReachesTheGoalFasterThanANovice() {
        // With a scripted partner on the agent's axis, the more skilled person
        // reaches the goal of the default layout in fewer steps on average.
        const sim::Layout layout = paperLayout();
        auto meanSteps = [&](const PersonProfile& profile) {
            sim::TrayWorld world(layout, 11);
            SimulatedPerson person(profile, layout, TrayAxis::Y, 5);
            int total = 0;
            for (int i = 0; i < 6; ++i)
                total += stepsToGoal(world, person);
            return total / 6.0;
        };
        const double expert = meanSteps(*PersonProfile::named("expert"));
        const double novice = meanSteps(*PersonProfile::named("novice"));
        QVERIFY2(expert < 150, qPrintable(QString("expert took %1 steps on average").arg(expert)));
        QVERIFY2(expert < novice,
                 qPrintable(QString("expert %1, novice %2").arg(expert).arg(novice)));
    }

    void randomPartnerIsSeededAndInRange() {
        RandomPartner a(TrayAxis::Y, 9), b(TrayAxis::Y, 9), c(TrayAxis::Y, 10);
        sim::Observation obs;
        bool differs = false;
        for (int t = 0; t < 50; ++t) {
            const double va = a.command(obs, t);
            QCOMPARE(va, b.command(obs, t));
            differs |= va != c.command(obs, t);
            QVERIFY(va >= -1.0 && va <= 1.0);
        }
        QVERIFY(differs);
        RandomPartner held(TrayAxis::Y, 9, 5);
        const double first = held.command(obs, 0);
        for (int t = 1; t < 5; ++t)
            QCOMPARE(held.command(obs, t), first);
    }

    // replan=1: when the ball is back behind the bar after the person had moved on
    // to the goal, the person aims at the waypoint under the bar again instead of
    // pushing the ball against the bar (where it sticks; the default never goes back).
    void replanningPersonGoesBackAroundTheBar() {
        const sim::Layout layout = paperLayout();
        QString why;
        auto profile = PersonProfile::parse("intermediate:delay=0,noise=0,replan=1", &why);
        QVERIFY2(profile && profile->replan, qPrintable(why));
        QVERIFY(PersonProfile::parse(profile->toSpec(), &why)->replan);
        QVERIFY(!PersonProfile::named("intermediate")->replan);
        QVERIFY(!PersonProfile::parse("replan=2", &why));
        QVERIFY2(why.contains("replan"), qPrintable(why));
        PersonProfile plain = *profile;
        plain.replan = false;
        SimulatedPerson replanning(*profile, layout, TrayAxis::Y, 1);
        SimulatedPerson fixed(plain, layout, TrayAxis::Y, 1);
        sim::Observation o;
        o.ballX = layout.path.front().x; // at the waypoint under the bar: on to the goal
        o.ballY = layout.path.front().y;
        for (SimulatedPerson* p : {&replanning, &fixed}) {
            p->beginEpisode(o);
            p->command(o, 0);
            QCOMPARE(p->target().x, layout.path.back().x);
        }
        // Pushed back up, left of the bar and touching it.
        o.ballX = -0.03;
        o.ballY = 0.15;
        fixed.command(o, 1);
        replanning.command(o, 1);
        QCOMPARE(fixed.target().x, layout.path.back().x);
        QVERIFY(fixed.lastHandAngleRad() > 0); // towards +x: into the bar
        QCOMPARE(replanning.target().x, layout.path.front().x);
        QVERIFY(replanning.lastHandAngleRad() < 0); // back towards the gap's side
        // Below the bar's end the goal is in sight again.
        o.ballX = -0.03;
        o.ballY = -0.11;
        replanning.command(o, 2);
        QCOMPARE(replanning.target().x, layout.path.back().x);
    }

    void keyboardValueIsSetFromAnotherThread() {
        KeyboardPartner k;
        QVERIFY(k.isPerson());
        sim::Observation obs;
        QCOMPARE(k.command(obs, 0), 0.0);
        std::thread gui([&] { k.setCommand(0.4); });
        gui.join();
        QCOMPARE(k.command(obs, 1), 0.4);
        k.setCommand(7.0);
        QCOMPARE(k.command(obs, 2), 1.0);
        k.setCommand(std::nan(""));
        QCOMPARE(k.command(obs, 3), 0.0);
        k.setKeys(true, false);
        QCOMPARE(k.command(obs, 4), -1.0);
        k.setKeys(true, true);
        QCOMPARE(k.command(obs, 5), 0.0);
    }
};

QTEST_GUILESS_MAIN(TestPartners)
#include "test_partners.moc"
