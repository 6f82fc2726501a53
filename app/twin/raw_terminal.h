#pragma once
// A terminal in raw, non-echoing mode for as long as a RawTerminal lives, and
// put back as it was on every way out: the destructor (a normal quit, an
// exception unwinding main), restore(), and restoreFromSignal(), which is
// async-signal-safe for the handlers of fatal and stop signals. One at a time
// per process.
//
// Raw here: no canonical lines, no echo, no signals from the keyboard (Ctrl-C
// and Ctrl-Z arrive as bytes; the reader decides), no XON/XOFF, no CR → NL;
// one byte makes read() return. Output processing stays on, so "\n" on
// stderr still begins a line.

#include <termios.h>

namespace cotilt::twin {

class RawTerminal {
public:
    // Raw mode on fd if it is a terminal and no other RawTerminal is active;
    // otherwise nothing (active() false).
    explicit RawTerminal(int fd);
    ~RawTerminal();
    RawTerminal(const RawTerminal&) = delete;
    RawTerminal& operator=(const RawTerminal&) = delete;

    bool active() const;
    // The saved mode back (and pending input discarded); idempotent.
    void restore();

    // For signal handlers (async-signal-safe): the saved mode back, or raw
    // again after SIGCONT. No-ops when no RawTerminal is active.
    static void restoreFromSignal();
    static void reapplyFromSignal();

    // The raw variant of a mode (what the constructor applies).
    static termios rawMode(const termios& cooked);

private:
    bool m_owner = false; // this one set raw mode (and will put it back)
};

} // namespace cotilt::twin
