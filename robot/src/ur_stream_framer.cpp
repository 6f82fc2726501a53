#include "cotilt/robot/ur_stream_framer.h"

#include "cotilt/robot/ur_state.h"

#include "byte_reader.h"

#include <algorithm>

namespace cotilt::robot {

void UrStreamFramer::feed(std::span<const std::uint8_t> bytes) {
    // Take the input in slices so a huge chunk never grows the buffer beyond
    // one message plus one slice.
    constexpr std::size_t slice = urMaxMessageBytes;
    while (!bytes.empty()) {
        const std::size_t n = std::min(slice, bytes.size());
        m_buffer.insert(m_buffer.end(), bytes.begin(), bytes.begin() + n);
        bytes = bytes.subspan(n);
        extract();
    }
}

void UrStreamFramer::extract() {
    for (;;) {
        const std::span<const std::uint8_t> view(m_buffer.data() + m_start,
                                                 m_buffer.size() - m_start);
        std::int32_t length = 0;
        if (!detail::readAt(view, 0, std::endian::big, length)) {
            break; // not even a length field yet
        }
        if (!isPlausibleUrMessageLength(length)) {
            if (!m_inResync) {
                m_inResync = true;
                ++m_resyncCount;
                m_lastError = checkUrMessageLength(length);
            }
            ++m_start;
            ++m_discardedBytes;
            continue;
        }
        if (view.size() < static_cast<std::size_t>(length)) {
            break; // wait for the rest
        }
        m_inResync = false;
        m_ready.emplace_back(view.begin(), view.begin() + length);
        m_start += static_cast<std::size_t>(length);
        if (m_ready.size() > maxPendingMessages) {
            m_ready.pop_front();
            ++m_droppedMessages;
        }
    }
    // Compact: keep only the unconsumed tail (< one maximum-size message).
    if (m_start > 0) {
        m_buffer.erase(m_buffer.begin(), m_buffer.begin() + static_cast<std::ptrdiff_t>(m_start));
        m_start = 0;
    }
}

bool UrStreamFramer::next(std::vector<std::uint8_t>& message) {
    if (m_ready.empty()) {
        return false;
    }
    message = std::move(m_ready.front());
    m_ready.pop_front();
    return true;
}

void UrStreamFramer::clear() {
    m_buffer.clear();
    m_start = 0;
    m_ready.clear();
    m_inResync = false;
}

} // namespace cotilt::robot
