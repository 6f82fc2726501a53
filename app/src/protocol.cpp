#include "cotilt/app/protocol.h"

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QJsonValue>

#include <climits>
#include <cmath>
#include <set>

namespace cotilt::app {

namespace {

// Line and column (1-based) of a byte offset, for error messages a person can follow.
std::pair<int, int> lineAndColumn(const QByteArray& text, int offset) {
    int line = 1;
    int column = 1;
    for (int i = 0; i < offset && i < text.size(); ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    return {line, column};
}

QString describe(const QJsonValue& value) {
    switch (value.type()) {
    case QJsonValue::Null:
        return QStringLiteral("null");
    case QJsonValue::Bool:
        return value.toBool() ? QStringLiteral("true") : QStringLiteral("false");
    case QJsonValue::Double:
        return QString::number(value.toDouble(), 'g', 15);
    case QJsonValue::String:
        return QStringLiteral("the string \"%1\"").arg(value.toString());
    case QJsonValue::Array:
        return QStringLiteral("an array");
    case QJsonValue::Object:
        return QStringLiteral("an object");
    case QJsonValue::Undefined:
        break;
    }
    return QStringLiteral("nothing");
}

class Reader {
public:
    explicit Reader(QString source)
        : m_source(std::move(source)) {}

    [[noreturn]] void fail(const QString& field, const QString& what) const {
        const QString where = field.isEmpty() ? m_source : m_source + QStringLiteral(": ") + field;
        throw ProtocolError((where + QStringLiteral(": ") + what).toStdString());
    }

    void rejectUnknownKeys(const QJsonObject& object, const QString& prefix,
                           const std::set<QString>& known) const {
        for (auto it = object.begin(); it != object.end(); ++it) {
            if (!known.count(it.key())) {
                QStringList names;
                for (const QString& k : known)
                    names << k;
                fail(prefix + it.key(), QStringLiteral("unknown key (known keys: %1)")
                                            .arg(names.join(QStringLiteral(", "))));
            }
        }
    }

    QJsonValue required(const QJsonObject& object, const QString& prefix,
                        const QString& key) const {
        if (!object.contains(key))
            fail(prefix + key, QStringLiteral("missing (required)"));
        return object.value(key);
    }

    long long integer(const QJsonValue& value, const QString& field, long long min,
                      long long max) const {
        if (!value.isDouble())
            fail(field, QStringLiteral("must be an integer (got %1)").arg(describe(value)));
        const double x = value.toDouble();
        if (!std::isfinite(x) || std::floor(x) != x)
            fail(field, QStringLiteral("must be an integer (got %1)").arg(describe(value)));
        if (x < static_cast<double>(min))
            fail(field, QStringLiteral("must be ≥ %1 (got %2)").arg(min).arg(describe(value)));
        if (x > static_cast<double>(max))
            fail(field, QStringLiteral("must be ≤ %1 (got %2)").arg(max).arg(describe(value)));
        return static_cast<long long>(x);
    }

    double number(const QJsonValue& value, const QString& field) const {
        if (!value.isDouble())
            fail(field, QStringLiteral("must be a number (got %1)").arg(describe(value)));
        return value.toDouble();
    }

    bool boolean(const QJsonValue& value, const QString& field) const {
        if (!value.isBool())
            fail(field, QStringLiteral("must be true or false (got %1)").arg(describe(value)));
        return value.toBool();
    }

    QString string(const QJsonValue& value, const QString& field) const {
        if (!value.isString())
            fail(field, QStringLiteral("must be a string (got %1)").arg(describe(value)));
        return value.toString();
    }

private:
    QString m_source;
};

const std::set<QString> kTopKeys = {
    QStringLiteral("name"),
    QStringLiteral("description"),
    QStringLiteral("schedule"),
    QStringLiteral("updatesPerStep"),
    QStringLiteral("episodeStepCap"),
    QStringLiteral("blocks"),
    QStringLiteral("humanHumanTrials"),
    QStringLiteral("probePartner"),
};
const std::set<QString> kBlockKeys = {
    QStringLiteral("interactionSteps"), QStringLiteral("offlineUpdates"),
    QStringLiteral("testTrials"),       QStringLiteral("probeTrials"),
    QStringLiteral("randomAgent"),
};

QString scheduleName(Schedule schedule) {
    return schedule == Schedule::Offline ? QStringLiteral("offline") : QStringLiteral("concurrent");
}

} // namespace

int Protocol::totalInteractionSteps() const {
    int total = 0;
    for (const ProtocolBlock& b : blocks)
        total += b.interactionSteps;
    return total;
}

long long Protocol::totalOfflineUpdates() const {
    long long total = 0;
    for (const ProtocolBlock& b : blocks)
        total += b.offlineUpdates;
    return total;
}

int Protocol::totalTestTrials() const {
    int total = 0;
    for (const ProtocolBlock& b : blocks)
        total += b.testTrials;
    return total;
}

int Protocol::totalTestTrialsAfterBlockZero() const {
    return blocks.empty() ? 0 : totalTestTrials() - blocks.front().testTrials;
}

int Protocol::totalProbeTrials() const {
    int total = 0;
    for (const ProtocolBlock& b : blocks)
        total += b.probeTrials;
    return total;
}

long long Protocol::totalUpdates() const {
    long long total = totalOfflineUpdates();
    if (schedule == Schedule::Concurrent) {
        for (const ProtocolBlock& b : blocks)
            total += std::llround(updatesPerStep * b.interactionSteps);
    }
    return total;
}

int Protocol::cumulativeInteractionSteps(int block) const {
    int total = 0;
    for (int i = 0; i <= block && i < static_cast<int>(blocks.size()); ++i)
        total += blocks[static_cast<size_t>(i)].interactionSteps;
    return total;
}

int Protocol::firstTrainingBlock() const {
    for (size_t i = 0; i < blocks.size(); ++i) {
        if (blocks[i].interactionSteps > 0)
            return static_cast<int>(i);
    }
    return -1;
}

int Protocol::lastTestBlock() const {
    for (size_t i = blocks.size(); i > 0; --i) {
        if (blocks[i - 1].testTrials > 0)
            return static_cast<int>(i - 1);
    }
    return -1;
}

QByteArray Protocol::toJson() const {
    QJsonObject root;
    root.insert(QStringLiteral("name"), name);
    root.insert(QStringLiteral("description"), description);
    root.insert(QStringLiteral("schedule"), scheduleName(schedule));
    if (schedule == Schedule::Concurrent)
        root.insert(QStringLiteral("updatesPerStep"), updatesPerStep);
    root.insert(QStringLiteral("episodeStepCap"), episodeStepCap);
    QJsonArray array;
    for (const ProtocolBlock& b : blocks) {
        QJsonObject block;
        block.insert(QStringLiteral("interactionSteps"), b.interactionSteps);
        block.insert(QStringLiteral("offlineUpdates"), b.offlineUpdates);
        block.insert(QStringLiteral("testTrials"), b.testTrials);
        block.insert(QStringLiteral("probeTrials"), b.probeTrials);
        block.insert(QStringLiteral("randomAgent"), b.randomAgent);
        array.append(block);
    }
    root.insert(QStringLiteral("blocks"), array);
    root.insert(QStringLiteral("humanHumanTrials"), humanHumanTrials);
    root.insert(QStringLiteral("probePartner"), probePartner);
    return QJsonDocument(root).toJson(QJsonDocument::Indented);
}

Protocol parseProtocol(const QByteArray& json, const QString& sourceName) {
    const Reader r(sourceName);
    QJsonParseError parseError;
    const QJsonDocument doc = QJsonDocument::fromJson(json, &parseError);
    if (parseError.error != QJsonParseError::NoError) {
        const auto [line, column] = lineAndColumn(json, parseError.offset);
        r.fail(QString(), QStringLiteral("malformed JSON at line %1, column %2 (offset %3): %4")
                              .arg(line)
                              .arg(column)
                              .arg(parseError.offset)
                              .arg(parseError.errorString()));
    }
    if (!doc.isObject())
        r.fail(QString(), QStringLiteral("the top level must be a JSON object"));
    const QJsonObject root = doc.object();
    r.rejectUnknownKeys(root, QString(), kTopKeys);

    Protocol p;
    p.name = r.string(r.required(root, QString(), QStringLiteral("name")), QStringLiteral("name"));
    if (p.name.trimmed().isEmpty())
        r.fail(QStringLiteral("name"), QStringLiteral("must not be empty"));
    if (root.contains(QStringLiteral("description"))) {
        p.description =
            r.string(root.value(QStringLiteral("description")), QStringLiteral("description"));
    }

    const QString schedule = r.string(r.required(root, QString(), QStringLiteral("schedule")),
                                      QStringLiteral("schedule"));
    if (schedule == QLatin1String("offline")) {
        p.schedule = Schedule::Offline;
    } else if (schedule == QLatin1String("concurrent")) {
        p.schedule = Schedule::Concurrent;
    } else {
        r.fail(QStringLiteral("schedule"),
               QStringLiteral("unknown schedule \"%1\" (use \"offline\" or \"concurrent\")")
                   .arg(schedule));
    }

    if (root.contains(QStringLiteral("updatesPerStep"))) {
        p.updatesPerStep = r.number(root.value(QStringLiteral("updatesPerStep")),
                                    QStringLiteral("updatesPerStep"));
    }
    if (p.schedule == Schedule::Concurrent) {
        if (!root.contains(QStringLiteral("updatesPerStep"))) {
            r.fail(QStringLiteral("updatesPerStep"),
                   QStringLiteral("missing (required by the concurrent schedule)"));
        }
        if (!(p.updatesPerStep > 0.0)) {
            r.fail(QStringLiteral("updatesPerStep"),
                   QStringLiteral("must be > 0 for the concurrent schedule (got %1)")
                       .arg(p.updatesPerStep));
        }
    } else if (p.updatesPerStep != 0.0) {
        r.fail(QStringLiteral("updatesPerStep"),
               QStringLiteral("only the concurrent schedule uses it (got %1 with schedule "
                              "\"offline\")")
                   .arg(p.updatesPerStep));
    }

    if (root.contains(QStringLiteral("episodeStepCap"))) {
        p.episodeStepCap =
            static_cast<int>(r.integer(root.value(QStringLiteral("episodeStepCap")),
                                       QStringLiteral("episodeStepCap"), 1, INT_MAX));
    }
    if (root.contains(QStringLiteral("humanHumanTrials"))) {
        p.humanHumanTrials =
            static_cast<int>(r.integer(root.value(QStringLiteral("humanHumanTrials")),
                                       QStringLiteral("humanHumanTrials"), 0, INT_MAX));
    }
    if (root.contains(QStringLiteral("probePartner"))) {
        p.probePartner =
            r.string(root.value(QStringLiteral("probePartner")), QStringLiteral("probePartner"));
        if (p.probePartner.trimmed().isEmpty())
            r.fail(QStringLiteral("probePartner"), QStringLiteral("must not be empty"));
    }

    const QJsonValue blocksValue = r.required(root, QString(), QStringLiteral("blocks"));
    if (!blocksValue.isArray()) {
        r.fail(QStringLiteral("blocks"),
               QStringLiteral("must be an array of blocks (got %1)").arg(describe(blocksValue)));
    }
    const QJsonArray blocks = blocksValue.toArray();
    if (blocks.isEmpty()) {
        r.fail(QStringLiteral("blocks"),
               QStringLiteral("no blocks: a protocol needs block 0 (the test before learning) "
                              "and at least one training block"));
    }
    long long steps = 0;
    long long tests = 0;
    for (qsizetype i = 0; i < blocks.size(); ++i) {
        const QString prefix = QStringLiteral("blocks[%1].").arg(i);
        const QJsonValue value = blocks.at(i);
        if (!value.isObject()) {
            r.fail(prefix.chopped(1),
                   QStringLiteral("must be an object (got %1)").arg(describe(value)));
        }
        const QJsonObject object = value.toObject();
        r.rejectUnknownKeys(object, prefix, kBlockKeys);
        ProtocolBlock b;
        b.interactionSteps = static_cast<int>(
            r.integer(r.required(object, prefix, QStringLiteral("interactionSteps")),
                      prefix + QStringLiteral("interactionSteps"), 0, INT_MAX));
        if (object.contains(QStringLiteral("offlineUpdates"))) {
            b.offlineUpdates =
                static_cast<int>(r.integer(object.value(QStringLiteral("offlineUpdates")),
                                           prefix + QStringLiteral("offlineUpdates"), 0, INT_MAX));
        } else if (p.schedule == Schedule::Offline) {
            r.fail(prefix + QStringLiteral("offlineUpdates"),
                   QStringLiteral("missing (required by the offline schedule)"));
        }
        b.testTrials =
            static_cast<int>(r.integer(r.required(object, prefix, QStringLiteral("testTrials")),
                                       prefix + QStringLiteral("testTrials"), 0, INT_MAX));
        if (object.contains(QStringLiteral("probeTrials"))) {
            b.probeTrials =
                static_cast<int>(r.integer(object.value(QStringLiteral("probeTrials")),
                                           prefix + QStringLiteral("probeTrials"), 0, INT_MAX));
        }
        if (i == 0) {
            if (b.interactionSteps != 0) {
                r.fail(prefix + QStringLiteral("interactionSteps"),
                       QStringLiteral("must be 0: block 0 is the test before any learning "
                                      "(got %1)")
                           .arg(b.interactionSteps));
            }
            if (b.offlineUpdates != 0) {
                r.fail(prefix + QStringLiteral("offlineUpdates"),
                       QStringLiteral("must be 0: block 0 has no data to learn from (got %1)")
                           .arg(b.offlineUpdates));
            }
            b.randomAgent = true;
            if (object.contains(QStringLiteral("randomAgent")) &&
                !r.boolean(object.value(QStringLiteral("randomAgent")),
                           prefix + QStringLiteral("randomAgent"))) {
                r.fail(prefix + QStringLiteral("randomAgent"),
                       QStringLiteral("must be true: in block 0 the agent has no policy yet "
                                      "and acts at random (got false)"));
            }
        } else if (object.contains(QStringLiteral("randomAgent"))) {
            b.randomAgent = r.boolean(object.value(QStringLiteral("randomAgent")),
                                      prefix + QStringLiteral("randomAgent"));
        }
        steps += b.interactionSteps;
        tests += b.testTrials;
        if (steps > INT_MAX || tests > INT_MAX)
            r.fail(prefix.chopped(1), QStringLiteral("the totals are too large"));
        p.blocks.push_back(b);
    }
    if (p.blocks.size() < 2 || p.totalInteractionSteps() == 0) {
        r.fail(QStringLiteral("blocks"),
               QStringLiteral("no training block: after block 0 at least one block needs "
                              "interactionSteps > 0"));
    }
    return p;
}

Protocol loadProtocolFile(const QString& path) {
    QFile file(path);
    if (!file.open(QIODevice::ReadOnly)) {
        throw ProtocolError(QStringLiteral("%1: cannot read the protocol file: %2")
                                .arg(path, file.errorString())
                                .toStdString());
    }
    return parseProtocol(file.readAll(), path);
}

QStringList shippedProtocolNames(const QString& resourcesDir) {
    QStringList names;
    const QDir dir(QDir(resourcesDir).filePath(QStringLiteral("protocols")));
    for (const QFileInfo& info :
         dir.entryInfoList({QStringLiteral("*.json")}, QDir::Files, QDir::Name)) {
        names << info.completeBaseName();
    }
    return names;
}

Protocol loadProtocol(const QString& nameOrPath, const QString& resourcesDir) {
    const bool looksLikePath = nameOrPath.contains(QLatin1Char('/')) ||
                               nameOrPath.endsWith(QLatin1String(".json")) ||
                               QFileInfo::exists(nameOrPath);
    if (looksLikePath)
        return loadProtocolFile(nameOrPath);
    const QString shipped =
        QDir(resourcesDir).filePath(QStringLiteral("protocols/%1.json").arg(nameOrPath));
    if (!QFileInfo::exists(shipped)) {
        const QStringList names = shippedProtocolNames(resourcesDir);
        throw ProtocolError(
            QStringLiteral("%1: no such protocol file, and not a shipped protocol "
                           "(shipped: %2)")
                .arg(nameOrPath, names.isEmpty() ? QStringLiteral("none found in ") + resourcesDir
                                                 : names.join(QStringLiteral(", ")))
                .toStdString());
    }
    return loadProtocolFile(shipped);
}

} // namespace cotilt::app
