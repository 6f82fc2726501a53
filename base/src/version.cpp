#include "cotilt/base/version.h"

#include "cotilt_git_revision.h" // generated at build time: COTILT_GIT_REVISION

namespace cotilt::base {

QString version() {
    return QStringLiteral(COTILT_VERSION);
}

QString gitRevision() {
    return QStringLiteral(COTILT_GIT_REVISION);
}

QString versionLine(const QString& program) {
    return QStringLiteral("%1 %2 (git %3)").arg(program, version(), gitRevision());
}

} // namespace cotilt::base
