#pragma once
// Byte-level helpers for the checkpoint file (private to agent/): a growing
// little-endian writer, a bounds-checked reader, FNV-1a checksum, and an
// atomic file write (temp file, fsync, rename, fsync of the directory).

#include "cotilt/agent/sac_agent.h"

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace cotilt::agent::detail {

class ByteWriter {
public:
    template <typename T>
    void put(T v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* p = reinterpret_cast<const char*>(&v);
        m_bytes.append(p, sizeof(T));
    }
    template <typename T>
    void putArray(const T* data, std::size_t n) {
        put<std::uint64_t>(n);
        m_bytes.append(reinterpret_cast<const char*>(data), n * sizeof(T));
    }
    std::string& bytes() { return m_bytes; }

private:
    std::string m_bytes;
};

class ByteReader {
public:
    ByteReader(const char* data, std::size_t size, std::string context)
        : m_data(data)
        , m_size(size)
        , m_context(std::move(context)) {}
    template <typename T>
    T get(const char* what) {
        need(sizeof(T), what);
        T v;
        std::memcpy(&v, m_data + m_pos, sizeof(T));
        m_pos += sizeof(T);
        return v;
    }
    // An array written by putArray; its length must be `expected` (if given).
    template <typename T>
    std::vector<T> getArray(const char* what, std::size_t expected = SIZE_MAX) {
        const auto n = get<std::uint64_t>(what);
        if (expected != SIZE_MAX && n != expected)
            fail(std::string(what) + " holds " + std::to_string(n) + " values, expected " +
                 std::to_string(expected));
        if (n > (m_size - m_pos) / sizeof(T))
            fail(std::string("truncated in ") + what);
        std::vector<T> v(n);
        std::memcpy(v.data(), m_data + m_pos, n * sizeof(T));
        m_pos += n * sizeof(T);
        return v;
    }
    bool atEnd() const { return m_pos == m_size; }
    [[noreturn]] void fail(const std::string& what) const {
        throw CheckpointError(m_context + ": " + what);
    }

private:
    void need(std::size_t n, const char* what) const {
        if (m_size - m_pos < n)
            fail(std::string("truncated in ") + what);
    }
    const char* m_data;
    std::size_t m_size;
    std::size_t m_pos = 0;
    std::string m_context;
};

std::uint64_t fnv1a64(const char* data, std::size_t n);

// Writes bytes to path atomically; throws CheckpointError naming path on failure.
void writeFileAtomically(const std::string& path, const std::string& bytes);
// Reads a whole file; throws CheckpointError naming path on failure.
std::string readFile(const std::string& path);

} // namespace cotilt::agent::detail
