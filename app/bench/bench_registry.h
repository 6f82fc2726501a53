#pragma once
// cotilt-bench subcommands. Each lives in app/bench/bench_<name>.cpp, prints
// one JSON line per figure on stdout, and returns a process exit code.

#include <QString>

#include <string>
#include <vector>

namespace cotilt::bench {

using Args = std::vector<std::string>;

struct Subcommand {
    const char* name;
    const char* summary;
    int (*run)(const Args& args);
};

// The shipped layouts and protocols (base/resources.h); when none are found,
// prints where it looked and exits with 3.
QString resourcesDir();

} // namespace cotilt::bench
