#pragma once
// The instruction set the programs were built for (COTILT_ISA, resolved at
// configure time): "portable" (any x86-64), "x86-64-v3" (AVX2 and FMA) or
// "native" (the build machine's). A program built for x86-64-v3 that starts on
// a processor without it stops at once with a message saying so and how to
// rebuild, instead of dying on the first AVX2 instruction.

namespace cotilt::base {

const char* buildIsa();

} // namespace cotilt::base
