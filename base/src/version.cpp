#include "cotilt/base/version.h"

#include "cotilt/base/isa.h"

#include "cotilt_git_revision.h" // generated at build time: COTILT_GIT_REVISION

namespace cotilt::base {

QString version() {
    return QStringLiteral(COTILT_VERSION);
}

QString gitRevision() {
    return QStringLiteral(COTILT_GIT_REVISION);
}

QString versionLine(const QString& program) {
    return QStringLiteral("%1 %2 [%3] (git %4)")
        .arg(program, version(), QString::fromLatin1(buildIsa()), gitRevision());
}

} // namespace cotilt::base
