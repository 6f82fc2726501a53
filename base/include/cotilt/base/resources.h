#pragma once
// Where a program finds the shipped layouts and protocols (resources/ in the
// source tree, share/cotilt when installed). Every program asks here, in this
// order:
//   1. $COTILT_RESOURCES, when set (then it is the only place: a wrong setting
//      is an error, not a silent fall-back to another copy);
//   2. <the program's folder>/../share/cotilt (an installed program, wherever
//      its prefix is: /usr, /usr/local, a relocated tree);
//   3. the source tree's resources/, compiled in (a program run from its build
//      folder); COTILT_NO_SOURCE_TREE=1 hides it (the package test).
// A folder counts when it holds protocols/ and layouts/.

#include <QString>
#include <QStringList>

namespace cotilt::base {

struct ResourceLocation {
    QString dir;       // the folder found, empty when none was
    QStringList tried; // every place looked at, in order, with why it was skipped
    bool found() const { return !dir.isEmpty(); }
    // "no shipped protocols and layouts found; looked in: ..." (one place a line).
    QString error() const;
};

// The resources of this program. `programDir` is the folder of the running
// executable; empty: QCoreApplication::applicationDirPath(), or /proc/self/exe
// before a QCoreApplication exists.
ResourceLocation locateResources(const QString& programDir = {});

// True if `dir` holds protocols/ and layouts/.
bool isResourceDir(const QString& dir);

} // namespace cotilt::base
