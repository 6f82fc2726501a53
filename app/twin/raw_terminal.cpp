#include "raw_terminal.h"

#include <csignal>
#include <unistd.h>

namespace cotilt::twin {

namespace {

// Plain globals so that signal handlers may read them: set before g_active.
int g_fd = -1;
termios g_cooked{};
termios g_raw{};
volatile std::sig_atomic_t g_active = 0;

} // namespace

termios RawTerminal::rawMode(const termios& cooked) {
    termios t = cooked;
    t.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ECHONL | ISIG | IEXTEN);
    t.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL | INLCR | IGNCR | ISTRIP);
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    return t;
}

RawTerminal::RawTerminal(int fd) {
    if (g_active || !::isatty(fd)) {
        return;
    }
    termios cooked{};
    if (::tcgetattr(fd, &cooked) != 0) {
        return;
    }
    g_fd = fd;
    g_cooked = cooked;
    g_raw = rawMode(cooked);
    if (::tcsetattr(fd, TCSANOW, &g_raw) == 0) {
        g_active = 1;
        m_owner = true;
    }
}

RawTerminal::~RawTerminal() {
    restore();
}

bool RawTerminal::active() const {
    return m_owner && g_active != 0;
}

void RawTerminal::restore() {
    if (m_owner && g_active) {
        g_active = 0;
        m_owner = false;
        ::tcsetattr(g_fd, TCSAFLUSH, &g_cooked);
    }
}

void RawTerminal::restoreFromSignal() {
    if (g_active) {
        ::tcsetattr(g_fd, TCSANOW, &g_cooked);
    }
}

void RawTerminal::reapplyFromSignal() {
    if (g_active) {
        ::tcsetattr(g_fd, TCSANOW, &g_raw);
    }
}

} // namespace cotilt::twin
