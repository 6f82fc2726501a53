// cotilt-run --design FILE (docs/study-design.md): the design read into the
// options, each subject's order checked before anything is written, and the
// summary's comparison per order group.

#include "run_common.h"

#include "cotilt/app/statistics.h"

#include <cstdio>
#include <map>

namespace cotilt::run {

using namespace cotilt::app;

std::optional<StudyDesign> readDesign(Options& o, const QString& resourcesDir) {
    if (o.design.isEmpty())
        return std::nullopt;
    // What the design settles is not also taken from the command line: one
    // of the two would silently lose.
    for (const char* settled :
         {"--protocol", "--layout", "--preset", "--sac", "--subjects", "--seed", "--hh-partner"}) {
        if (o.given.contains(QLatin1String(settled)))
            throw Failure(kExitBadArguments,
                          QStringLiteral("%1 with --design: the design file names it (edit %2)")
                              .arg(QLatin1String(settled), o.design));
    }
    if (o.resume)
        throw Failure(kExitBadArguments,
                      QStringLiteral("--resume with --design: a resumed study runs the plans it "
                                     "recorded; give --db FILE --resume alone"));
    StudyDesign d;
    try {
        d = loadStudyDesignFile(o.design);
        (void)designProtocol(d, resourcesDir, o.design);
    } catch (const std::exception& e) {
        throw Failure(kExitBadFiles, QString::fromUtf8(e.what()));
    }
    try {
        (void)sim::resolveLayout(designLayoutPath(d).toStdString(), resourcesDir.toStdString());
    } catch (const std::exception& e) {
        throw Failure(kExitBadFiles, QStringLiteral("%1: layout: %2").arg(o.design, e.what()));
    }
    o.protocol = designProtocolPath(d);
    o.layout = designLayoutPath(d);
    o.preset = d.preset;
    o.subjects = d.subjects;
    o.subjectsGiven = true;
    o.seed = d.seed;
    // A simulated study has nobody at the keys, and no expert's tray off the rig.
    const HhPartner hh = parseHhPartner(d.humanHumanPartner); // the design checked it
    if (hhPartnerIsPersonHere(hh) || (hh == HhPartner::MocapExpert && o.backendGiven != "rig"))
        throw Failure(
            kExitBadArguments,
            QStringLiteral("%1: humanHumanPartner \"%2\" needs %3; cotilt-run --design "
                           "runs \"simulated-expert\"%4 (or run the design from the "
                           "GUI's study design)")
                .arg(o.design, d.humanHumanPartner,
                     hhPartnerIsPersonHere(hh) ? QStringLiteral("a person at the GUI")
                                               : QStringLiteral("the rig (--backend rig)"),
                     hhPartnerIsPersonHere(hh) ? QStringLiteral(", or \"mocap-expert\" on the rig")
                                               : QString()));
    o.hhPartner = d.humanHumanPartner;
    return d;
}

void checkDesignOrders(const Inputs& in, const Options& o) {
    if (!in.design)
        return;
    try {
        for (int k = 0; k < in.design->subjects; ++k)
            (void)subjectDesign(*in.design, in.protocol, k, o.design);
    } catch (const std::exception& e) {
        throw Failure(kExitBadFiles, QString::fromUtf8(e.what()));
    }
}

void printOrderGroups(const std::vector<SubjectComparison>& comparisons) {
    // Per order: the subjects' means of each condition, averaged over the subjects.
    struct Group {
        int subjects = 0, same = 0, tested = 0;
        double humanAgent = 0, humanHuman = 0;
    };
    std::map<QString, Group> groups;
    for (const SubjectComparison& c : comparisons) {
        Group& g = groups[c.order];
        ++g.subjects;
        g.humanAgent += c.humanAgent.mean;
        g.humanHuman += c.humanHuman.mean;
        if (c.test.valid) {
            ++g.tested;
            g.same += c.test.p < 0.05 ? 0 : 1;
        }
    }
    if (groups.empty())
        return;
    std::printf("\n%-10s %8s %12s %12s %12s %s\n", "order", "subjects", "human-agent",
                "human-human", "difference", "n.s. (p >= 0.05)");
    for (const auto& [order, g] : groups) {
        const double ha = g.humanAgent / g.subjects;
        const double hh = g.humanHuman / g.subjects;
        std::printf("%-10s %8d %12s %12s %12s %d of %d\n", qPrintable(order), g.subjects,
                    qPrintable(fmt(ha)), qPrintable(fmt(hh)), qPrintable(fmt(ha - hh)), g.same,
                    g.tested);
    }
}

} // namespace cotilt::run
