#pragma once
// Duplicate keys in a JSON text. QJsonDocument (and so every reader of
// layouts, protocols, sweep specs, study designs and rig calibrations) keeps
// the last of two equal keys silently; each reader asks this first and refuses
// the file, naming the key.

#include <QByteArray>
#include <QString>

#include <optional>
#include <set>
#include <vector>

namespace cotilt::base {

// The first key that appears twice in one object of `json` (which must be
// valid JSON), as its path ("blocks[1].testTrials"), and the byte offset of the
// second one; nullopt if none. QJsonDocument keeps the last of duplicates
// silently, so every reader checks this first. Keys are compared as written
// (escapes not decoded).
struct DuplicateKey {
    QString path;
    int offset = 0;
};
inline std::optional<DuplicateKey> findDuplicateKey(const QByteArray& json) {
    struct Level {
        bool object = false;
        bool expectKey = false;
        int index = 0;      // arrays: the element
        QByteArray current; // objects: the key of the value being read
        std::set<QByteArray> keys;
    };
    std::vector<Level> stack;
    auto path = [&](const QByteArray& last) {
        QString out;
        for (std::size_t i = 1; i < stack.size(); ++i) {
            const Level& parent = stack[i - 1];
            if (parent.object)
                out += (out.isEmpty() ? QString() : QStringLiteral(".")) +
                       QString::fromUtf8(parent.current);
            else
                out += QStringLiteral("[%1]").arg(parent.index);
        }
        return out + (out.isEmpty() ? QString() : QStringLiteral(".")) + QString::fromUtf8(last);
    };
    for (int i = 0; i < json.size(); ++i) {
        const char c = json[i];
        if (c == '"') {
            const int start = ++i;
            while (i < json.size() && json[i] != '"')
                i += json[i] == '\\' ? 2 : 1;
            if (!stack.empty() && stack.back().object && stack.back().expectKey) {
                Level& level = stack.back();
                const QByteArray key = json.mid(start, i - start);
                level.expectKey = false;
                level.current = key;
                if (!level.keys.insert(key).second)
                    return DuplicateKey{path(key), start - 1};
            }
        } else if (c == '{' || c == '[') {
            Level level;
            level.object = c == '{';
            level.expectKey = level.object;
            stack.push_back(std::move(level));
        } else if (c == '}' || c == ']') {
            if (!stack.empty())
                stack.pop_back();
        } else if (c == ',' && !stack.empty()) {
            if (stack.back().object)
                stack.back().expectKey = true;
            else
                ++stack.back().index;
        }
    }
    return std::nullopt;
}

} // namespace cotilt::base
