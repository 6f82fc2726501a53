#pragma once
// Reassembles realtime-interface messages from a TCP byte stream cut at
// arbitrary points. A length field that no message can have is garbage: the
// framer drops bytes until a plausible length appears again, so one corrupt
// message costs that message, not the connection. Memory is bounded: it never
// holds more than one maximum-size message. No Qt here.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <string>
#include <vector>

namespace cotilt::robot {

class UrStreamFramer {
public:
    // Appends received bytes; complete messages become available to next().
    void feed(std::span<const std::uint8_t> bytes);

    // Moves the oldest complete message (length field included) into `message`.
    bool next(std::vector<std::uint8_t>& message);

    // Bytes thrown away while resynchronising, and how many times that began.
    std::uint64_t discardedBytes() const { return m_discardedBytes; }
    std::uint64_t resyncCount() const { return m_resyncCount; }
    // Why the last resynchronisation started (for the experimenter's log).
    const std::string& lastError() const { return m_lastError; }

    std::size_t bufferedBytes() const { return m_buffer.size() - m_start; }
    std::size_t pendingMessages() const { return m_ready.size(); }
    // Complete messages dropped because the reader fell behind.
    std::uint64_t droppedMessages() const { return m_droppedMessages; }

    // Forget everything buffered (after a reconnect).
    void clear();

    // Complete messages kept before the oldest are dropped (a slow reader gets
    // the newest state, not a growing backlog).
    static constexpr std::size_t maxPendingMessages = 64;

private:
    void extract();

    std::vector<std::uint8_t> m_buffer;
    std::size_t m_start = 0; // first unconsumed byte of m_buffer
    std::deque<std::vector<std::uint8_t>> m_ready;
    std::uint64_t m_droppedMessages = 0;
    std::uint64_t m_discardedBytes = 0;
    std::uint64_t m_resyncCount = 0;
    bool m_inResync = false;
    std::string m_lastError;
};

} // namespace cotilt::robot
