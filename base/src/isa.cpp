// Compiled for plain x86-64 whatever COTILT_ISA is (base/CMakeLists.txt), so
// that the check below runs on any processor.

#include "cotilt/base/isa.h"

#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace cotilt::base {

const char* buildIsa() {
    return COTILT_ISA_NAME;
}

namespace {

// Before the other static initialisers of the program (priority 101).
__attribute__((constructor(101))) void refuseAMissingInstructionSet() {
#if defined(__x86_64__)
    if (std::strcmp(COTILT_ISA_NAME, "x86-64-v3") != 0)
        return;
    __builtin_cpu_init();
    if (__builtin_cpu_supports("x86-64-v3"))
        return;
    static const char message[] =
        "cotilt: this build needs an x86-64-v3 processor (AVX2, FMA) and this one is not; "
        "rebuild with COTILT_CMAKE_ARGS=-DCOTILT_ISA=portable, or install the Debian package\n";
    // write(2): nothing of the C++ runtime is needed this early.
    [[maybe_unused]] const auto n = ::write(2, message, sizeof(message) - 1);
    ::_exit(70);
#endif
}

} // namespace

} // namespace cotilt::base
