#pragma once
// Shared by test_sweep and test_sweep_slurm: running cotilt-sweep, writing a
// spec, reading a job's scores.

#include "cotilt/app/study_database.h"
#include "support/run_program.h"

#include <QDir>
#include <QFile>
#include <QProcess>
#include <QtTest>

namespace sweeptest {

using Run = cotilt::testing::ProgramRun;

inline Run cotiltSweep(const QStringList& args, int timeoutMs = 120000) {
    return cotilt::testing::runProgram(COTILT_SWEEP_BINARY, args, timeoutMs);
}

inline bool writeFile(const QString& path, const QByteArray& text) {
    return cotilt::testing::writeTextFile(path, text);
}

// Every episode of a job's database as "attempt/block/phase/idx: steps score",
// interrupted ones marked: what "the same numbers" means.
inline QStringList jobScores(const QString& db) {
    cotilt::app::StudyDatabase study(db);
    QStringList out;
    for (const auto& s : study.sessions()) {
        for (const auto& e : study.episodes(s.id)) {
            if (e.interrupted)
                continue;
            out << QStringLiteral("%1/%2/%3: %4 %5 %6")
                       .arg(e.block)
                       .arg(cotilt::app::phaseName(e.phase))
                       .arg(e.index)
                       .arg(e.steps)
                       .arg(e.score)
                       .arg(e.episodeReturn, 0, 'g', 17);
        }
    }
    return out;
}

} // namespace sweeptest
