#pragma once
// Option parsing for the learner's benchmarks: "--name value" pairs, every
// option known in advance, bad input reported with the option's name.

#include "bench_registry.h"

#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>

namespace cotilt::bench {

class BenchOptions {
public:
    // known: option name (without "--") → default value. "--help" throws HelpRequested.
    struct HelpRequested {};

    BenchOptions(const Args& args, std::map<std::string, std::string> known)
        : m_values(std::move(known)) {
        for (std::size_t i = 0; i < args.size(); ++i) {
            const std::string& a = args[i];
            if (a == "--help" || a == "-h")
                throw HelpRequested{};
            if (a.rfind("--", 0) != 0)
                throw std::invalid_argument("unexpected argument '" + a + "'");
            const std::string name = a.substr(2);
            if (!m_values.count(name))
                throw std::invalid_argument("unknown option '" + a + "'");
            if (i + 1 >= args.size())
                throw std::invalid_argument("option '" + a + "' needs a value");
            m_values[name] = args[++i];
        }
    }

    std::string str(const std::string& name) const { return m_values.at(name); }
    long long integer(const std::string& name) const {
        const std::string& v = m_values.at(name);
        char* end = nullptr;
        const long long x = std::strtoll(v.c_str(), &end, 10);
        if (v.empty() || *end)
            throw std::invalid_argument("option '--" + name + "' needs an integer, got '" + v +
                                        "'");
        return x;
    }
    double real(const std::string& name) const {
        const std::string& v = m_values.at(name);
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end)
            throw std::invalid_argument("option '--" + name + "' needs a number, got '" + v + "'");
        return x;
    }
    bool given(const std::string& name) const { return !m_values.at(name).empty(); }

private:
    std::map<std::string, std::string> m_values;
};

} // namespace cotilt::bench
