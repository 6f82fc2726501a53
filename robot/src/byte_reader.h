#pragma once
// Bounds-checked reading of fixed-size fields from a byte buffer. Every read
// says whether it fitted; nothing here can read past the end.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

namespace cotilt::robot::detail {

template <typename T>
T byteSwapped(T value) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) {
        const unsigned char tmp = bytes[i];
        bytes[i] = bytes[sizeof(T) - 1 - i];
        bytes[sizeof(T) - 1 - i] = tmp;
    }
    std::memcpy(&value, bytes, sizeof(T));
    return value;
}

// Reads a T at `offset` in the given byte order; false if it does not fit.
template <typename T>
bool readAt(std::span<const std::uint8_t> data, std::size_t offset, std::endian order, T& out) {
    if (offset > data.size() || data.size() - offset < sizeof(T)) {
        return false;
    }
    T value;
    std::memcpy(&value, data.data() + offset, sizeof(T));
    if (order != std::endian::native) {
        value = byteSwapped(value);
    }
    out = value;
    return true;
}

// A cursor over little- or big-endian data that remembers the first failure.
class ByteReader {
public:
    ByteReader(std::span<const std::uint8_t> data, std::endian order)
        : m_data(data)
        , m_order(order) {}

    template <typename T>
    bool read(T& out) {
        if (!readAt(m_data, m_pos, m_order, out)) {
            return false;
        }
        m_pos += sizeof(T);
        return true;
    }

    bool skip(std::size_t bytes) {
        if (bytes > remaining()) {
            return false;
        }
        m_pos += bytes;
        return true;
    }

    // A NUL-terminated string of at most maxBytes (terminator included).
    bool readCString(std::string& out, std::size_t maxBytes) {
        const std::size_t limit = remaining() < maxBytes ? remaining() : maxBytes;
        const auto* begin = m_data.data() + m_pos;
        const void* nul = std::memchr(begin, 0, limit);
        if (nul == nullptr) {
            return false;
        }
        const auto length = static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - begin);
        out.assign(reinterpret_cast<const char*>(begin), length);
        m_pos += length + 1;
        return true;
    }

    std::size_t position() const { return m_pos; }
    std::size_t remaining() const { return m_data.size() - m_pos; }

private:
    std::span<const std::uint8_t> m_data;
    std::endian m_order;
    std::size_t m_pos = 0;
};

} // namespace cotilt::robot::detail
