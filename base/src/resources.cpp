#include "cotilt/base/resources.h"

#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>

namespace cotilt::base {

namespace {

QString runningProgramDir() {
    if (QCoreApplication::instance())
        return QCoreApplication::applicationDirPath();
    const QFileInfo self(QStringLiteral("/proc/self/exe"));
    return QFileInfo(self.canonicalFilePath()).absolutePath();
}

} // namespace

bool isResourceDir(const QString& dir) {
    return !dir.isEmpty() && QFileInfo(dir + "/protocols").isDir() &&
           QFileInfo(dir + "/layouts").isDir();
}

QString ResourceLocation::error() const {
    QString text = QStringLiteral("the shipped protocols and layouts were not found; looked in:");
    for (const QString& place : tried)
        text += QStringLiteral("\n  ") + place;
    text += QStringLiteral("\nset COTILT_RESOURCES to a folder holding protocols/ and layouts/ "
                           "(resources/ of the source tree, or <prefix>/share/cotilt)");
    return text;
}

ResourceLocation locateResources(const QString& programDir) {
    ResourceLocation r;
    const QString env = qEnvironmentVariable("COTILT_RESOURCES");
    if (!env.isEmpty()) {
        const QString dir = QDir(env).absolutePath();
        if (isResourceDir(dir))
            r.dir = dir;
        else
            r.tried << QStringLiteral("%1 (COTILT_RESOURCES: no protocols/ and layouts/ there)")
                           .arg(QDir::toNativeSeparators(dir));
        return r;
    }
    r.tried << QStringLiteral("COTILT_RESOURCES (not set)");

    const QString exeDir = programDir.isEmpty() ? runningProgramDir() : programDir;
    const QString installed = QDir::cleanPath(exeDir + "/../share/cotilt");
    if (isResourceDir(installed)) {
        r.dir = installed;
        return r;
    }
    r.tried << QStringLiteral("%1 (beside the program: no protocols/ and layouts/ there)")
                   .arg(QDir::toNativeSeparators(installed));

    const QString source = QStringLiteral(COTILT_SOURCE_RESOURCES);
    if (qEnvironmentVariable("COTILT_NO_SOURCE_TREE") == QLatin1String("1")) {
        r.tried << QStringLiteral("%1 (the source tree: hidden by COTILT_NO_SOURCE_TREE=1)")
                       .arg(QDir::toNativeSeparators(source));
        return r;
    }
    if (isResourceDir(source)) {
        r.dir = source;
        return r;
    }
    r.tried << QStringLiteral("%1 (the source tree it was built from: not there)")
                   .arg(QDir::toNativeSeparators(source));
    return r;
}

} // namespace cotilt::base
