#include "cotilt/robot/natnet.h"

#include "byte_reader.h"

#include <algorithm>
#include <cstring>

namespace cotilt::robot {

namespace {

using detail::ByteReader;

constexpr std::endian kOrder = std::endian::little;
constexpr std::size_t kRigidBodyBytes = 38;     // i32 id, 7 × f32, f32 error, i16 params
constexpr std::size_t kLabeledMarkerBytes = 26; // i32 id, 4 × f32, i16 params, f32 residual
constexpr std::size_t kMaxNameBytes = 256;

// Parsing state shared by the section readers: the first error wins.
struct FrameReader {
    ByteReader in;
    std::string error;

    bool fail(const std::string& what) {
        if (error.empty()) {
            error = "NatNet frame: " + what + " (at byte " + std::to_string(in.position()) + ")";
        }
        return false;
    }

    template <typename T>
    bool field(T& out, const char* name) {
        if (!in.read(out)) {
            return fail(std::string("packet ends inside ") + name);
        }
        return true;
    }

    // A count that cannot be negative nor promise more elements than the
    // remaining bytes could hold at minElementBytes each.
    bool count(std::int32_t& out, const char* section, std::size_t minElementBytes) {
        if (!field(out, section)) {
            return false;
        }
        if (out < 0) {
            return fail(std::string(section) + " count is negative (" + std::to_string(out) + ")");
        }
        if (minElementBytes > 0 &&
            static_cast<std::uint64_t>(out) > in.remaining() / minElementBytes) {
            return fail(std::string(section) + " count " + std::to_string(out) +
                        " does not fit in the " + std::to_string(in.remaining()) + " bytes left");
        }
        return true;
    }

    // 4.x: the i32 byte size that follows a section's count.
    bool sectionBytes(std::int32_t& out, const char* section) {
        if (!field(out, section)) {
            return false;
        }
        if (out < 0 || static_cast<std::uint64_t>(out) > in.remaining()) {
            return fail(std::string(section) + " byte size " + std::to_string(out) +
                        " exceeds the " + std::to_string(in.remaining()) + " bytes left");
        }
        return true;
    }

    bool vec3(NatNetVec3& v, const char* what) {
        return field(v.x, what) && field(v.y, what) && field(v.z, what);
    }

    bool rigidBody(NatNetRigidBody& rb) {
        return field(rb.id, "rigid body id") && vec3(rb.position, "rigid body position") &&
               field(rb.orientation[0], "rigid body orientation") &&
               field(rb.orientation[1], "rigid body orientation") &&
               field(rb.orientation[2], "rigid body orientation") &&
               field(rb.orientation[3], "rigid body orientation") &&
               field(rb.meanErrorM, "rigid body mean error") &&
               field(rb.params, "rigid body params");
    }

    // Skips `n` rigid bodies without keeping them (skeletons, 3.x).
    bool skipRigidBodies(std::int32_t n, const char* what) {
        if (static_cast<std::uint64_t>(n) > in.remaining() / kRigidBodyBytes) {
            return fail(std::string(what) + " rigid body count " + std::to_string(n) +
                        " does not fit");
        }
        in.skip(static_cast<std::size_t>(n) * kRigidBodyBytes);
        return true;
    }

    // Force plates and devices share one layout: id, channels of float frames.
    bool skipChannelDevices(std::int32_t n, const char* what) {
        for (std::int32_t i = 0; i < n; ++i) {
            std::int32_t id = 0;
            std::int32_t channels = 0;
            if (!field(id, what) || !count(channels, what, 4)) {
                return false;
            }
            for (std::int32_t c = 0; c < channels; ++c) {
                std::int32_t frames = 0;
                if (!count(frames, what, 4)) {
                    return false;
                }
                in.skip(static_cast<std::size_t>(frames) * 4);
            }
        }
        return true;
    }

    // 4.x: after parsing a section, the consumed bytes must match its size.
    bool consumedExactly(std::size_t start, std::int32_t declared, const char* section) {
        const std::size_t used = in.position() - start;
        if (used != static_cast<std::size_t>(declared)) {
            return fail(std::string(section) + " declares " + std::to_string(declared) +
                        " bytes but its contents take " + std::to_string(used));
        }
        return true;
    }

    // The frame's sections, in the order they come. Each returns false when
    // the frame cannot be read on; an error inside an element is kept (the
    // first wins) and reading goes on to the section's end.

    // Marker sets: cstring name, i32 n, n × 3 f32.
    bool markerSets(NatNetFrame& f, bool v4) {
        std::int32_t n = 0;
        std::int32_t bytes = 0;
        if (!count(n, "marker set", 5) || (v4 && !sectionBytes(bytes, "marker set section"))) {
            return false;
        }
        const std::size_t start = in.position();
        for (std::int32_t i = 0; i < n; ++i) {
            NatNetMarkerSet set;
            if (!in.readCString(set.name, kMaxNameBytes)) {
                return fail("marker set name is not a NUL-terminated string of at most 256 bytes");
            }
            std::int32_t markers = 0;
            if (!count(markers, "marker set marker", 12)) {
                return false;
            }
            set.markers.resize(static_cast<std::size_t>(markers));
            for (auto& m : set.markers) {
                vec3(m, "marker set marker");
            }
            f.markerSets.push_back(std::move(set));
        }
        return !v4 || consumedExactly(start, bytes, "marker set section");
    }

    // Unlabeled ("other") markers.
    bool unlabeledMarkers(NatNetFrame& f, bool v4) {
        std::int32_t n = 0;
        std::int32_t bytes = 0;
        if (!count(n, "unlabeled marker", 12) ||
            (v4 && !sectionBytes(bytes, "unlabeled marker section"))) {
            return false;
        }
        const std::size_t start = in.position();
        f.unlabeledMarkers.resize(static_cast<std::size_t>(n));
        for (auto& m : f.unlabeledMarkers) {
            vec3(m, "unlabeled marker");
        }
        return !v4 || consumedExactly(start, bytes, "unlabeled marker section");
    }

    bool rigidBodies(NatNetFrame& f, bool v4) {
        std::int32_t n = 0;
        std::int32_t bytes = 0;
        if (!count(n, "rigid body", kRigidBodyBytes) ||
            (v4 && !sectionBytes(bytes, "rigid body section"))) {
            return false;
        }
        const std::size_t start = in.position();
        f.rigidBodies.resize(static_cast<std::size_t>(n));
        for (auto& rb : f.rigidBodies) {
            rigidBody(rb);
        }
        return !v4 || consumedExactly(start, bytes, "rigid body section");
    }

    // Skeletons: 4.x skips by size; 3.x walks them (id, rigid bodies).
    bool skeletons(NatNetFrame& f, bool v4) {
        if (!count(f.skeletonCount, "skeleton", 8)) {
            return false;
        }
        if (v4) {
            return skipSection("skeleton section");
        }
        for (std::int32_t i = 0; i < f.skeletonCount; ++i) {
            std::int32_t id = 0;
            std::int32_t bodies = 0;
            if (!field(id, "skeleton id") || !count(bodies, "skeleton rigid body", 38) ||
                !skipRigidBodies(bodies, "skeleton")) {
                return false;
            }
        }
        return true;
    }

    // Assets (4.1+), skipped by size.
    bool assets(NatNetFrame& f) {
        return count(f.assetCount, "asset", 0) && skipSection("asset section");
    }

    bool labeledMarkers(NatNetFrame& f, bool v4) {
        std::int32_t n = 0;
        std::int32_t bytes = 0;
        if (!count(n, "labeled marker", kLabeledMarkerBytes) ||
            (v4 && !sectionBytes(bytes, "labeled marker section"))) {
            return false;
        }
        const std::size_t start = in.position();
        f.labeledMarkers.resize(static_cast<std::size_t>(n));
        for (auto& m : f.labeledMarkers) {
            (void)(field(m.id, "labeled marker id") &&
                   vec3(m.position, "labeled marker position") &&
                   field(m.sizeM, "labeled marker size") &&
                   field(m.params, "labeled marker params") &&
                   field(m.residualM, "labeled marker residual"));
        }
        return !v4 || consumedExactly(start, bytes, "labeled marker section");
    }

    // Force plates, then devices: skipped.
    bool forcePlatesAndDevices(NatNetFrame& f, bool v4) {
        for (auto [counter, name] :
             {std::pair{&f.forcePlateCount, "force plate"}, std::pair{&f.deviceCount, "device"}}) {
            if (!count(*counter, name, 8)) {
                return false;
            }
            if (v4 ? !skipSection(name) : !skipChannelDevices(*counter, name)) {
                return false;
            }
        }
        return true;
    }

    // Timecode, timestamps, (4.1+) the precision timestamp, params and the
    // end-of-data tag.
    bool suffix(NatNetFrame& f, bool hasAssets) {
        if (!field(f.timecode, "timecode") || !field(f.timecodeSub, "timecode") ||
            !field(f.timestampS, "timestamp") ||
            !field(f.stampCameraMidExposure, "high-resolution timestamps") ||
            !field(f.stampDataReceived, "high-resolution timestamps") ||
            !field(f.stampTransmit, "high-resolution timestamps")) {
            return false;
        }
        if (hasAssets) {
            std::uint32_t secs = 0;
            std::uint32_t frac = 0;
            if (!field(secs, "precision timestamp") || !field(frac, "precision timestamp")) {
                return false;
            }
        }
        std::int32_t endOfData = 0;
        return field(f.params, "frame params") && field(endOfData, "end-of-data tag");
    }

    // 4.x: a section's byte size, then that many bytes skipped.
    bool skipSection(const char* section) {
        std::int32_t bytes = 0;
        if (!sectionBytes(bytes, section)) {
            return false;
        }
        in.skip(static_cast<std::size_t>(bytes));
        return true;
    }
};

template <typename T>
void put(std::vector<std::uint8_t>& out, T value) {
    if constexpr (std::endian::native != kOrder) {
        value = detail::byteSwapped(value);
    }
    const std::size_t at = out.size();
    out.resize(at + sizeof(T));
    std::memcpy(out.data() + at, &value, sizeof(T));
}

void putVec3(std::vector<std::uint8_t>& out, const NatNetVec3& v) {
    put(out, v.x);
    put(out, v.y);
    put(out, v.z);
}

void patchI32(std::vector<std::uint8_t>& out, std::size_t at, std::int32_t value) {
    std::vector<std::uint8_t> tmp;
    put(tmp, value);
    std::memcpy(out.data() + at, tmp.data(), 4);
}

} // namespace

std::string NatNetVersion::toString() const {
    return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(build) + "." +
           std::to_string(revision);
}

const NatNetRigidBody* NatNetFrame::rigidBody(std::int32_t id) const {
    for (const auto& rb : rigidBodies) {
        if (rb.id == id) {
            return &rb;
        }
    }
    return nullptr;
}

const NatNetLabeledMarker* NatNetFrame::labeledMarker(std::int32_t id) const {
    for (const auto& m : labeledMarkers) {
        if (m.id == id) {
            return &m;
        }
    }
    return nullptr;
}

std::string checkNatNetVersion(const NatNetVersion& version) {
    if (version.major == 3 || version.major == 4) {
        return {};
    }
    return "NatNet version " + version.toString() +
           " is not supported (cotilt reads NatNet 3.x and 4.x; set Motive's streaming to one of "
           "them)";
}

NatNetParse<NatNetPacket> parseNatNetPacket(std::span<const std::uint8_t> datagram) {
    NatNetParse<NatNetPacket> result;
    std::uint16_t id = 0;
    std::uint16_t bytes = 0;
    if (!detail::readAt(datagram, 0, kOrder, id) || !detail::readAt(datagram, 2, kOrder, bytes)) {
        result.error = "NatNet packet: " + std::to_string(datagram.size()) +
                       " bytes, too short for the 4-byte header";
        return result;
    }
    if (datagram.size() - 4 < bytes) {
        result.error = "NatNet packet: header announces " + std::to_string(bytes) +
                       " payload bytes but only " + std::to_string(datagram.size() - 4) +
                       " arrived (message id " + std::to_string(id) + ")";
        return result;
    }
    result.value = NatNetPacket{id, datagram.subspan(4, bytes)};
    return result;
}

NatNetParse<NatNetServerInfo> parseNatNetServerInfo(std::span<const std::uint8_t> payload) {
    NatNetParse<NatNetServerInfo> result;
    constexpr std::size_t needed = kMaxNameBytes + 4 + 4;
    if (payload.size() < needed) {
        result.error = "NatNet SERVERINFO: " + std::to_string(payload.size()) +
                       " bytes, needs at least " + std::to_string(needed) +
                       " (name[256], app version[4], NatNet version[4])";
        return result;
    }
    NatNetServerInfo info;
    const auto* name = reinterpret_cast<const char*>(payload.data());
    info.appName.assign(name, std::find(name, name + kMaxNameBytes, '\0'));
    for (std::size_t i = 0; i < 4; ++i) {
        info.appVersion[i] = payload[kMaxNameBytes + i];
    }
    info.natnetVersion.major = payload[kMaxNameBytes + 4];
    info.natnetVersion.minor = payload[kMaxNameBytes + 5];
    info.natnetVersion.build = payload[kMaxNameBytes + 6];
    info.natnetVersion.revision = payload[kMaxNameBytes + 7];
    result.value = std::move(info);
    return result;
}

NatNetParse<NatNetFrame> parseNatNetFrame(std::span<const std::uint8_t> payload,
                                          const NatNetVersion& version) {
    NatNetParse<NatNetFrame> result;
    if (std::string why = checkNatNetVersion(version); !why.empty()) {
        result.error = std::move(why);
        return result;
    }
    const bool v4 = version.major >= 4;
    const bool hasAssets = version.atLeast(4, 1);
    FrameReader r{ByteReader(payload, kOrder), {}};
    NatNetFrame f;
    const bool read = r.field(f.frameNumber, "frame number") && r.markerSets(f, v4) &&
                      r.unlabeledMarkers(f, v4) && r.rigidBodies(f, v4) && r.skeletons(f, v4) &&
                      (!hasAssets || r.assets(f)) && r.labeledMarkers(f, v4) &&
                      r.forcePlatesAndDevices(f, v4) && r.suffix(f, hasAssets);
    if (!read || !r.error.empty()) {
        result.error = r.error;
        return result;
    }
    result.value = std::move(f);
    return result;
}

std::vector<std::uint8_t> encodeNatNetPacket(std::uint16_t messageId,
                                             std::span<const std::uint8_t> payload) {
    std::vector<std::uint8_t> out;
    if (payload.size() > 0xFFFF) {
        return out; // cannot be announced in a u16; callers check for empty
    }
    out.resize(4 + payload.size());
    const std::uint16_t header[2] = {messageId, static_cast<std::uint16_t>(payload.size())};
    for (std::size_t i = 0; i < 2; ++i) {
        out[2 * i] = static_cast<std::uint8_t>(header[i] & 0xff); // little-endian
        out[2 * i + 1] = static_cast<std::uint8_t>(header[i] >> 8);
    }
    if (!payload.empty()) {
        std::memcpy(out.data() + 4, payload.data(), payload.size());
    }
    return out;
}

std::vector<std::uint8_t> encodeNatNetServerInfo(const NatNetServerInfo& info) {
    std::vector<std::uint8_t> out(kMaxNameBytes + 8, 0);
    std::memcpy(out.data(), info.appName.data(), std::min(info.appName.size(), kMaxNameBytes - 1));
    const auto& v = info.natnetVersion;
    const int parts[4] = {v.major, v.minor, v.build, v.revision};
    for (std::size_t i = 0; i < 4; ++i) {
        out[kMaxNameBytes + i] = info.appVersion[i];
        out[kMaxNameBytes + 4 + i] = static_cast<std::uint8_t>(parts[i]);
    }
    return out;
}

std::vector<std::uint8_t> encodeNatNetFrame(const NatNetFrame& f, const NatNetVersion& version) {
    const bool v4 = version.major >= 4;
    const bool hasAssets = version.atLeast(4, 1);
    std::vector<std::uint8_t> out;
    // Writes a count and, in 4.x, a size placeholder; returns where the size goes.
    auto beginSection = [&](std::int32_t count) {
        put(out, count);
        const std::size_t at = out.size();
        if (v4) {
            put(out, std::int32_t{0});
        }
        return at;
    };
    auto endSection = [&](std::size_t at) {
        if (v4) {
            patchI32(out, at, static_cast<std::int32_t>(out.size() - at - 4));
        }
    };

    put(out, f.frameNumber);
    std::size_t at = beginSection(static_cast<std::int32_t>(f.markerSets.size()));
    for (const auto& set : f.markerSets) {
        const std::string name = set.name.substr(0, kMaxNameBytes - 1);
        out.insert(out.end(), name.begin(), name.end());
        out.push_back(0);
        put(out, static_cast<std::int32_t>(set.markers.size()));
        for (const auto& m : set.markers) {
            putVec3(out, m);
        }
    }
    endSection(at);
    at = beginSection(static_cast<std::int32_t>(f.unlabeledMarkers.size()));
    for (const auto& m : f.unlabeledMarkers) {
        putVec3(out, m);
    }
    endSection(at);
    at = beginSection(static_cast<std::int32_t>(f.rigidBodies.size()));
    for (const auto& rb : f.rigidBodies) {
        put(out, rb.id);
        putVec3(out, rb.position);
        for (float q : rb.orientation) {
            put(out, q);
        }
        put(out, rb.meanErrorM);
        put(out, rb.params);
    }
    endSection(at);
    endSection(beginSection(0)); // skeletons: none
    if (hasAssets) {
        endSection(beginSection(0)); // assets: none
    }
    at = beginSection(static_cast<std::int32_t>(f.labeledMarkers.size()));
    for (const auto& m : f.labeledMarkers) {
        put(out, m.id);
        putVec3(out, m.position);
        put(out, m.sizeM);
        put(out, m.params);
        put(out, m.residualM);
    }
    endSection(at);
    endSection(beginSection(0)); // force plates: none
    endSection(beginSection(0)); // devices: none
    put(out, f.timecode);
    put(out, f.timecodeSub);
    put(out, f.timestampS);
    put(out, f.stampCameraMidExposure);
    put(out, f.stampDataReceived);
    put(out, f.stampTransmit);
    if (hasAssets) {
        put(out, std::uint32_t{0});
        put(out, std::uint32_t{0});
    }
    put(out, f.params);
    put(out, std::int32_t{0}); // end of data
    return out;
}

} // namespace cotilt::robot
