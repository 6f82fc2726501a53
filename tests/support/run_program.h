#pragma once
// Running one of cotilt's programs from a test: its exit code and output.
// Shared by every test that drives cotilt-run, cotilt-sweep or cotilt-bench
// as a user would, from the command line.

#include <QByteArray>
#include <QFile>
#include <QIODevice>
#include <QProcess>
#include <QProcessEnvironment>
#include <QString>
#include <QStringList>

namespace cotilt::testing {

struct ProgramRun {
    int exitCode = -1; // -2: killed by a signal or crashed; -1: did not finish in time
    QString out;
    QString err;
};

// Runs `program` with `args` (in `workDir` when given, with `env` when not
// empty) and waits up to `timeoutMs`; a program that does not finish is
// killed and reported with err "timed out".
inline ProgramRun runProgram(const QString& program, const QStringList& args,
                             int timeoutMs = 120000, const QString& workDir = {},
                             const QProcessEnvironment& env = {}) {
    QProcess p;
    if (!workDir.isEmpty())
        p.setWorkingDirectory(workDir);
    if (!env.isEmpty())
        p.setProcessEnvironment(env);
    p.start(program, args);
    ProgramRun r;
    if (!p.waitForFinished(timeoutMs)) {
        p.kill();
        p.waitForFinished();
        r.err = QStringLiteral("timed out");
        return r;
    }
    r.exitCode = p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -2;
    r.out = QString::fromUtf8(p.readAllStandardOutput());
    r.err = QString::fromUtf8(p.readAllStandardError());
    return r;
}

// Writes `text` to `path`, replacing it; false if it could not be written whole.
inline bool writeTextFile(const QString& path, const QByteArray& text) {
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate))
        return false;
    return f.write(text) == text.size();
}

} // namespace cotilt::testing
