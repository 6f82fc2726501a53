// A short smoke of `cotilt-bench robustness` and `cotilt-bench layouts` (the
// full suite is a benchmark, docs/learner-robustness.md): four generated
// layouts (the fourth held out) × the weak partner × one seed on the smoke
// protocol with two jobs, then the held-out layout alone and the last two
// layouts (--skip 2) with one job. Every run completes, a run's figures do
// not depend on the job or on what ran beside it, the held-out layout is
// reported on its own, and bad options are refused with exit code 2. The
// first goal's training block is reported.

#include "support/run_program.h"

#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QRegularExpression>
#include <QTemporaryDir>
#include <QtTest>

#include <map>

namespace {

using Run = cotilt::testing::ProgramRun;

Run bench(const QStringList& args) {
    return cotilt::testing::runProgram(COTILT_BENCH_BINARY, args);
}

std::vector<QJsonObject> records(const QString& out, const QString& figure) {
    std::vector<QJsonObject> v;
    for (const QString& line : out.split('\n', Qt::SkipEmptyParts)) {
        const QJsonObject o = QJsonDocument::fromJson(line.toUtf8()).object();
        if (o.value("figure").toString() == figure || o.value("bench").toString() == figure)
            v.push_back(o);
    }
    return v;
}

} // namespace

class TestBenchRobustness : public QObject {
    Q_OBJECT

private slots:
    void smokeOfTheSuite() {
        const QStringList args = {"robustness", "--layouts",   "4", "--partners",
                                  "weak",       "--seeds",     "1", "--protocol",
                                  "smoke",      "--hh-trials", "2"};
        const Run two = bench(args + QStringList{"--jobs", "2"});
        QVERIFY2(two.exitCode == 0, qPrintable(two.err));
        // The held-out layout alone, one job: the same figures as above.
        const Run one = bench(args + QStringList{"--jobs", "1", "--part", "heldout"});
        QVERIFY2(one.exitCode == 0, qPrintable(one.err));
        auto byLayout = [](const Run& r) {
            std::map<QString, QJsonObject> m;
            for (QJsonObject o : records(r.out, "robustness_run")) {
                o.remove("wall_s");
                m[o.value("layout").toString()] = o;
            }
            return m;
        };
        // The rest of a suite that stopped after two layouts.
        const Run rest = bench(args + QStringList{"--jobs", "1", "--skip", "2"});
        QVERIFY2(rest.exitCode == 0, qPrintable(rest.err));
        const auto a = byLayout(two), b = byLayout(one), c = byLayout(rest);
        QCOMPARE(int(a.size()), 4);
        QCOMPARE(int(b.size()), 1);
        QVERIFY(b.count("gen-2026-3"));
        // The same figures whichever job ran the run, and whatever ran beside it.
        QCOMPARE(a.at("gen-2026-3"), b.at("gen-2026-3"));
        QCOMPARE(int(c.size()), 2);
        QCOMPARE(c.at("gen-2026-2"), a.at("gen-2026-2"));
        QCOMPARE(c.at("gen-2026-3"), a.at("gen-2026-3"));
        int heldOut = 0;
        for (const auto& [name, o] : a) {
            QVERIFY(o.value("completed").toBool());
            QVERIFY(o.value("hh_mean").isDouble());
            // The one training block is block 1; no goal in it is null.
            const QJsonValue firstGoal = o.value("first_goal_block");
            QVERIFY2(firstGoal.isNull() || firstGoal.toInt(-1) == 1,
                     qPrintable(QString::number(firstGoal.toDouble())));
            // Never 150 in one block of 50 steps: both step counts are null.
            QVERIFY(o.contains("learned_steps_to_150"));
            QCOMPARE(o.value("learned_steps_to_150").isNull(), o.value("steps_to_150").isNull());
            QVERIFY(o.value("curve").isArray());
            QCOMPARE(o.value("curve").toArray().size(), 2); // block 0 and the one training block
            heldOut += o.value("held_out").toBool() ? 1 : 0;
        }
        QCOMPARE(heldOut, 1);
        QCOMPARE(a.at("gen-2026-3").value("held_out").toBool(), true);
        const auto summaries = records(two.out, "robustness_summary");
        QCOMPARE(int(summaries.size()), 3); // tuning, heldout, all
        QCOMPARE(summaries[0].value("part").toString(), QString("tuning"));
        QCOMPARE(summaries[0].value("runs").toInt(), 3);
        QCOMPARE(summaries[1].value("part").toString(), QString("heldout"));
        QCOMPARE(summaries[1].value("runs").toInt(), 1);
        for (const QJsonObject& o : summaries)
            QVERIFY(o.contains("median_learned_steps_to_150"));
    }

    void theFirstGoalsBlockIsReported() {
        // One training block of 600 steps without updates: the expert and the
        // random agent reach the goal of the first two layouts in it, so the
        // first goal's block is 1 (the smoke above, with 50 steps and the weak
        // partner, has none: null).
        QTemporaryDir dir;
        QFile f(dir.filePath("goal.json"));
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write(R"({"name": "goal", "schedule": "offline", "episodeStepCap": 200,
            "blocks": [
              {"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 1, "probeTrials": 0,
               "randomAgent": true},
              {"interactionSteps": 600, "offlineUpdates": 0, "testTrials": 1, "probeTrials": 0,
               "randomAgent": true}],
            "humanHumanTrials": 1, "probePartner": "intermediate"})");
        f.close();
        const Run r = bench({"robustness", "--layouts", "2", "--partners", "expert", "--seeds", "1",
                             "--protocol", f.fileName(), "--hh-trials", "1", "--jobs", "1"});
        QVERIFY2(r.exitCode == 0, qPrintable(r.err));
        const auto runs = records(r.out, "robustness_run");
        QCOMPARE(int(runs.size()), 2);
        for (const QJsonObject& o : runs)
            QCOMPARE(o.value("first_goal_block").toInt(-1), 1);
    }

    void layoutsWritesValidFiles() {
        QTemporaryDir dir;
        const Run r = bench({"layouts", "--generate", "2", "--seed", "5", "--out", dir.path(),
                             "--difficulty-seeds", "1"});
        QVERIFY2(r.exitCode == 0, qPrintable(r.err));
        const auto lines = records(r.out, "layouts");
        QCOMPARE(int(lines.size()), 2);
        for (const QJsonObject& o : lines) {
            QCOMPARE(o.value("path_follower_reached").toInt(), 25);
            QVERIFY(o.value("block0_mean").isDouble());
            QVERIFY(o.value("block1_goals").isDouble());
            // The file passes the layout check of `cotilt-bench sim --mode check`.
            const Run check =
                bench({"sim", "--mode", "check", "--layout", o.value("file").toString()});
            QVERIFY2(check.exitCode == 0, qPrintable(check.out + check.err));
        }
    }

    void everyPresetRunsInTheSpeedBenches() {
        // The presets as the bench lists them; each runs in the benches that
        // take the random phase out (paper-n3's waiting actor needs the phase,
        // and was refused there).
        const Run help = bench({"sac", "--help"});
        const QRegularExpression line("P: ([a-z0-9, -]+) \\(default");
        const QRegularExpressionMatch m = line.match(help.out + help.err);
        QVERIFY2(m.hasMatch(), qPrintable(help.out + help.err));
        const QStringList presets = m.captured(1).split(", ");
        QVERIFY2(presets.contains("paper-n3-droq"), qPrintable(m.captured(1)));
        for (const QString& p : presets) {
            Run r = bench({"sac", "--seconds", "0.2", "--bound-seconds", "0.1", "--preset", p});
            QVERIFY2(r.exitCode == 0, qPrintable(p + ": " + r.err));
            r = bench({"learn-pendulum", "--steps", "300", "--warmup", "100", "--eval-every", "0",
                       "--preset", p});
            QVERIFY2(r.exitCode == 0, qPrintable(p + ": " + r.err));
        }
    }

    void badOptionsAreRefused() {
        QCOMPARE(bench({"robustness", "--partners", "nobody"}).exitCode, 2);
        QCOMPARE(bench({"robustness", "--part", "some"}).exitCode, 2);
        QCOMPARE(bench({"robustness", "--skip", "-1"}).exitCode, 2);
        const Run all = bench({"robustness", "--part", "heldout", "--skip", "5"});
        QCOMPARE(all.exitCode, 2);
        QVERIFY2(all.err.contains("--skip 5") && all.err.contains("5 layouts"),
                 qPrintable(all.err));
        QCOMPARE(bench({"layouts", "--generate", "3"}).exitCode, 2); // no --out
    }
};

QTEST_GUILESS_MAIN(TestBenchRobustness)
#include "test_bench_robustness.moc"
