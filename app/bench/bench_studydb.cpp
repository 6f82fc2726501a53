// cotilt-bench studydb: how fast a big study database is to look back on
// (docs/analysis.md): the session browser's list, the start of an episode
// replay, and the study report, on a database given with --db.
//   --build       first make the database with cotilt-run: 10 subjects, each
//                 5 blocks of 20,000 random interaction steps (no updates) with
//                 5 test trials after each and 10 human–human trials, about
//                 10⁶ transitions (minutes; kept, so later runs reuse it)
//   --repeat N    timings per figure (default 5; the report: at most 3)
// One JSON line per figure on stdout: each figure's median, all its runs and
// its target.

#include "bench_json.h"
#include "bench_options.h"

#include "cotilt/app/replay_episode.h"
#include "cotilt/app/study_analysis.h"
#include "cotilt/app/study_database.h"

#include <QCoreApplication>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QProcess>
#include <QTemporaryDir>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace cotilt::bench {

namespace {

using namespace cotilt::app;

const char* const kBigProtocol = R"({
  "name": "big",
  "description": "cotilt-bench studydb: 10^5 random interaction steps per subject, no updates",
  "schedule": "offline",
  "episodeStepCap": 200,
  "blocks": [
    {"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 5, "probeTrials": 0, "randomAgent": true},
    {"interactionSteps": 20000, "offlineUpdates": 0, "testTrials": 5, "probeTrials": 0, "randomAgent": true},
    {"interactionSteps": 20000, "offlineUpdates": 0, "testTrials": 5, "probeTrials": 0, "randomAgent": true},
    {"interactionSteps": 20000, "offlineUpdates": 0, "testTrials": 5, "probeTrials": 0, "randomAgent": true},
    {"interactionSteps": 20000, "offlineUpdates": 0, "testTrials": 5, "probeTrials": 0, "randomAgent": true},
    {"interactionSteps": 20000, "offlineUpdates": 0, "testTrials": 5, "probeTrials": 0, "randomAgent": true}
  ],
  "humanHumanTrials": 10,
  "probePartner": "intermediate"
}
)";

QString beside(const char* program) {
    return QDir(QCoreApplication::applicationDirPath()).filePath(QString::fromLatin1(program));
}

double timeOnce(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

void printFigure(const char* figure, const std::vector<double>& runs, double targetMax,
                 const std::string& extra) {
    std::string all;
    for (double r : runs) {
        if (!all.empty())
            all += ',';
        all += jsonNumber(r, 4);
    }
    std::printf("{\"figure\":\"%s\",\"median_s\":%s,\"runs_s\":[%s],\"target_max_s\":%s%s}\n",
                figure, jsonNumber(median(runs), 4).c_str(), all.c_str(),
                jsonNumber(targetMax, 2).c_str(), extra.c_str());
    std::fflush(stdout);
}

void buildDatabase(const QString& db) {
    QTemporaryDir tmp;
    const QString protocol = tmp.filePath(QStringLiteral("big.json"));
    QFile f(protocol);
    const QByteArray text(kBigProtocol);
    if (!f.open(QIODevice::WriteOnly) || f.write(text) != text.size())
        throw std::runtime_error("cannot write " + protocol.toStdString());
    f.close();
    std::fprintf(stderr, "cotilt-bench studydb: building %s with cotilt-run (minutes)\n",
                 qPrintable(db));
    QProcess run;
    run.setProcessChannelMode(QProcess::ForwardedErrorChannel);
    run.start(beside("cotilt-run"),
              {"--protocol", protocol, "--subjects", "10", "--seed", "1", "--db", db});
    if (!run.waitForFinished(-1) || run.exitStatus() != QProcess::NormalExit || run.exitCode() != 0)
        throw std::runtime_error("cotilt-run could not build " + db.toStdString());
}

// Episodes to replay: the middle one of each session's episodes.
std::vector<EpisodeRecord> replayChoices(const StudyDatabase& db) {
    std::vector<EpisodeRecord> out;
    for (const SessionOverview& o : sessionOverviews(db)) {
        const QVector<EpisodeRecord> eps = db.episodes(o.session.id);
        if (!eps.isEmpty())
            out.push_back(eps[eps.size() / 2]);
    }
    return out;
}

int runStudyDb(const Args& args) {
    int argc = 1;
    char name[] = "cotilt-bench";
    char* argv[] = {name, nullptr};
    QCoreApplication app(argc, argv);
    const BenchOptions opt(args, {{"db", ""}, {"build", "0"}, {"repeat", "5"}});
    if (!opt.given("db"))
        throw std::invalid_argument("option '--db' is required (the study database to time)");
    const QString path = QString::fromStdString(opt.str("db"));
    const int repeat = static_cast<int>(opt.integer("repeat"));
    if (repeat < 1 || repeat > 100)
        throw std::invalid_argument("option '--repeat' must be in 1..100");
    if (opt.integer("build") != 0 && !QFileInfo::exists(path))
        buildDatabase(path);
    if (!QFileInfo::exists(path))
        throw std::invalid_argument("--db " + path.toStdString() +
                                    ": no such file (add --build 1 to make one)");

    qint64 transitions = 0;
    int sessions = 0;
    {
        const StudyDatabase db = StudyDatabase::openReadOnly(path);
        for (const SessionOverview& o : sessionOverviews(db)) {
            transitions += db.transitionCount(o.session.id);
            ++sessions;
        }
    }
    const std::string size = ",\"sessions\":" + std::to_string(sessions) +
                             ",\"transitions\":" + std::to_string(transitions) +
                             ",\"bytes\":" + std::to_string(QFileInfo(path).size());

    // The browser: a read-only connection, then every session's row.
    std::vector<double> list;
    for (int i = 0; i < repeat; ++i)
        list.push_back(timeOnce([&] {
            const StudyDatabase db = StudyDatabase::openReadOnly(path);
            if (sessionOverviews(db).size() != sessions)
                throw std::runtime_error("the session list changed while it was timed");
        }));
    printFigure("browser_list", list, 0.5, size);

    // A replay: one episode's row, its transitions and the layout, from the
    // browser's open connection.
    const StudyDatabase db = StudyDatabase::openReadOnly(path);
    const std::vector<EpisodeRecord> choices = replayChoices(db);
    if (choices.empty())
        throw std::runtime_error(path.toStdString() + " has no episodes to replay");
    std::vector<double> replay;
    int steps = 0;
    for (int i = 0; i < repeat; ++i) {
        const EpisodeRecord& e = choices[static_cast<std::size_t>(i) % choices.size()];
        replay.push_back(timeOnce([&] {
            steps = static_cast<int>(
                loadReplayEpisode(db, e.sessionId, e.attempt, e.seq).transitions.size());
        }));
    }
    printFigure("replay_start", replay, 0.1,
                size + ",\"last_episode_steps\":" + std::to_string(steps));

    // The report, as a user runs it.
    const QString report = beside("cotilt-report");
    if (!QFileInfo::exists(report)) {
        std::fprintf(stderr, "cotilt-bench studydb: no cotilt-report beside cotilt-bench (a build "
                             "without the GUI): no report figure\n");
        return 0;
    }
    QTemporaryDir out;
    std::vector<double> written;
    for (int i = 0; i < std::min(repeat, 3); ++i) {
        int code = -1;
        written.push_back(timeOnce([&] {
            code = QProcess::execute(report, {path, "-o", out.filePath("report.pdf")});
        }));
        if (code != 0)
            throw std::runtime_error("cotilt-report failed on " + path.toStdString());
    }
    printFigure("report_pdf", written, 10.0, size);
    return 0;
}

} // namespace

int benchStudyDb(const Args& args) {
    try {
        return runStudyDb(args);
    } catch (const BenchOptions::HelpRequested&) {
        std::printf("usage: cotilt-bench studydb --db FILE [--build 1] [--repeat 5]\n"
                    "The session browser's list, an episode replay's start and the study\n"
                    "report on FILE; --build 1 first makes a study of about 10^6 transitions\n"
                    "there with cotilt-run, if FILE does not exist.\n");
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-bench studydb: %s\n", e.what());
        return 2;
    }
}

} // namespace cotilt::bench
