// libFuzzer target: the UR realtime stream framer and state parser.
// The first input byte picks how the rest is cut into TCP chunks; every
// framed message is parsed. Invariants checked (a violation aborts):
// the framer's buffer stays bounded, every framed message has a plausible
// length, and every accepted state holds only finite values.

#include "cotilt/robot/ur_state.h"
#include "cotilt/robot/ur_stream_framer.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

using namespace cotilt::robot;

namespace {
void check(bool ok) {
    if (!ok) {
        std::abort();
    }
}

void checkState(const UrStateParse& p) {
    check(p.state.has_value() != !p.error.empty());
    if (!p.state) {
        return;
    }
    const UrState& s = *p.state;
    check(std::isfinite(s.timeSeconds) && std::isfinite(s.speedScaling));
    for (int i = 0; i < 6; ++i) {
        check(std::isfinite(s.qActual[i]) && std::isfinite(s.qdActual[i]) &&
              std::isfinite(s.toolVectorActual[i]) && std::isfinite(s.tcpSpeedActual[i]));
    }
    check(s.messageBytes >= urMinMessageBytes && s.messageBytes <= urMaxMessageBytes);
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> all(data, size);
    checkState(parseUrState(all));
    if (size == 0) {
        return 0;
    }
    const std::size_t chunk = 1 + data[0] * 7u;
    UrStreamFramer framer;
    std::vector<std::uint8_t> message;
    std::size_t messages = 0;
    for (std::size_t pos = 1; pos < size; pos += chunk) {
        framer.feed(all.subspan(pos, std::min(chunk, size - pos)));
        check(framer.bufferedBytes() < urMaxMessageBytes);
        check(framer.pendingMessages() <= UrStreamFramer::maxPendingMessages);
        while (framer.next(message)) {
            check(message.size() >= urMinMessageBytes && message.size() <= urMaxMessageBytes);
            checkState(parseUrState(message));
            ++messages;
        }
    }
    // Every input byte was framed, discarded or is still buffered.
    check(framer.discardedBytes() + framer.bufferedBytes() <= size - 1);
    (void)messages;
    return 0;
}
