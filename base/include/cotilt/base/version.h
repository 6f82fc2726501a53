#pragma once
// The version every program prints for --version: the project's version (the
// root CMakeLists.txt) and the git revision it was built from
// (`git describe --always --dirty`, "unknown" outside a git checkout).

#include <QString>

namespace cotilt::base {

QString version();     // "0.1.0"
QString gitRevision(); // "c18462b0a1b2", "c18462b0a1b2-dirty" or "unknown"
// "<program> 0.1.0 [x86-64-v3] (git c18462b0a1b2)", the line --version prints
// (the bracket: the instruction set, cotilt/base/isa.h).
QString versionLine(const QString& program);

} // namespace cotilt::base
