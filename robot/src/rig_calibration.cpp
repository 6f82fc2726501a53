#include "cotilt/robot/rig_calibration.h"

#include "cotilt/base/json_duplicates.h"

#include <QDateTime>
#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QSaveFile>

#include <cmath>

namespace cotilt::robot {

namespace {

constexpr const char* kFormat = "cotilt-rig-calibration";
constexpr int kVersion = 1;

template <std::size_t N>
QJsonArray toArray(const std::array<double, N>& v) {
    QJsonArray a;
    for (double x : v) {
        a.append(x);
    }
    return a;
}

template <std::size_t N>
bool readArray(const QJsonObject& o, const char* section, const char* key,
               std::array<double, N>& out, QString* error) {
    const QJsonValue v = o.value(QLatin1String(key));
    if (!v.isArray() || v.toArray().size() != static_cast<qsizetype>(N)) {
        *error = QStringLiteral("calibration: \"%1.%2\" must be an array of %3 numbers")
                     .arg(QLatin1String(section), QLatin1String(key))
                     .arg(N);
        return false;
    }
    const QJsonArray a = v.toArray();
    for (std::size_t i = 0; i < N; ++i) {
        if (!a[static_cast<qsizetype>(i)].isDouble() ||
            !std::isfinite(a[static_cast<qsizetype>(i)].toDouble())) {
            *error = QStringLiteral("calibration: \"%1.%2\"[%3] is not a finite number")
                         .arg(QLatin1String(section), QLatin1String(key))
                         .arg(i);
            return false;
        }
        out[i] = a[static_cast<qsizetype>(i)].toDouble();
    }
    return true;
}

bool readId(const QJsonObject& o, const char* key, std::int32_t& out, QString* error) {
    const QJsonValue v = o.value(QLatin1String(key));
    const double d = v.toDouble(std::nan(""));
    if (!v.isDouble() || std::floor(d) != d || d < -1 || d > 2147483647.0) {
        *error = QStringLiteral("calibration: \"mocap.%1\" must be a whole number ≥ -1 (-1 = none)")
                     .arg(QLatin1String(key));
        return false;
    }
    out = static_cast<std::int32_t>(d);
    return true;
}

bool isZeroQuat(const std::array<double, 4>& q) {
    return q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] < 1e-6;
}

// The expert's hand tray is optional: both keys or neither, its own rigid
// body, a level pose that is not zero.
bool readExpertHandTray(const QJsonObject& m, MocapTrayCalibration& c, QString* err) {
    const bool hasId = m.contains("expertHandTrayRigidBodyId");
    if (hasId != m.contains("expertHandTrayLevelQuat")) {
        *err = QStringLiteral("calibration: \"mocap.expertHandTrayRigidBodyId\" and "
                              "\"mocap.expertHandTrayLevelQuat\" go together: give both or "
                              "neither");
        return false;
    }
    if (!hasId) {
        c.expertHandTrayRigidBodyId = -1;
        return true;
    }
    if (!readId(m, "expertHandTrayRigidBodyId", c.expertHandTrayRigidBodyId, err) ||
        !readArray(m, "mocap", "expertHandTrayLevelQuat", c.expertHandTrayLevelQuat, err)) {
        return false;
    }
    if (c.expertHandTrayRigidBodyId < 0 || c.expertHandTrayRigidBodyId == c.handTrayRigidBodyId ||
        c.expertHandTrayRigidBodyId == c.ballRigidBodyId) {
        *err = QStringLiteral("calibration: \"mocap.expertHandTrayRigidBodyId\" %1 must be a "
                              "rigid body id >= 0 of its own (the subject's hand tray is %2, the "
                              "ball %3)")
                   .arg(c.expertHandTrayRigidBodyId)
                   .arg(c.handTrayRigidBodyId)
                   .arg(c.ballRigidBodyId);
        return false;
    }
    if (isZeroQuat(c.expertHandTrayLevelQuat)) {
        *err = QStringLiteral("calibration: \"mocap.expertHandTrayLevelQuat\" is zero; capture "
                              "the expert's hand tray's level pose again");
        return false;
    }
    return true;
}

} // namespace

QJsonObject RigCalibration::toJson() const {
    QJsonObject r;
    r["trayRotationInTool"] = toArray(robot.trayRotationInTool);
    r["trayOriginInToolM"] = toArray(robot.trayOriginInToolM);
    r["levelTrayInBase"] = toArray(robot.levelTrayInBase);
    QJsonObject m;
    m["trayOriginM"] = toArray(mocap.trayOriginM);
    m["trayXAxis"] = toArray(mocap.trayXAxis);
    m["trayYAxis"] = toArray(mocap.trayYAxis);
    m["ballRigidBodyId"] = mocap.ballRigidBodyId;
    m["ballMarkerId"] = mocap.ballMarkerId;
    m["handTrayRigidBodyId"] = mocap.handTrayRigidBodyId;
    m["handTrayLevelQuat"] = toArray(mocap.handTrayLevelQuat);
    if (mocap.expertHandTrayRigidBodyId >= 0) {
        m["expertHandTrayRigidBodyId"] = mocap.expertHandTrayRigidBodyId;
        m["expertHandTrayLevelQuat"] = toArray(mocap.expertHandTrayLevelQuat);
    }
    QJsonObject o;
    o["format"] = kFormat;
    o["version"] = kVersion;
    o["study"] = study;
    o["created"] =
        created.isEmpty() ? QDateTime::currentDateTimeUtc().toString(Qt::ISODate) : created;
    o["robot"] = r;
    o["mocap"] = m;
    return o;
}

std::optional<RigCalibration> RigCalibration::fromJson(const QJsonObject& o, QString* error) {
    QString scratch;
    QString* err = error ? error : &scratch;
    if (o.value("format").toString() != QLatin1String(kFormat)) {
        *err = QStringLiteral("calibration: \"format\" must be \"%1\"").arg(kFormat);
        return std::nullopt;
    }
    if (o.value("version").toInt(-1) != kVersion) {
        *err = QStringLiteral("calibration: \"version\" %1 is not supported (expected %2)")
                   .arg(o.value("version").toVariant().toString())
                   .arg(kVersion);
        return std::nullopt;
    }
    RigCalibration c;
    c.study = o.value("study").toString();
    c.created = o.value("created").toString();
    if (!o.value("robot").isObject() || !o.value("mocap").isObject()) {
        *err = QStringLiteral("calibration: \"robot\" and \"mocap\" sections are required");
        return std::nullopt;
    }
    const QJsonObject r = o.value("robot").toObject();
    const QJsonObject m = o.value("mocap").toObject();
    if (!readArray(r, "robot", "trayRotationInTool", c.robot.trayRotationInTool, err) ||
        !readArray(r, "robot", "trayOriginInToolM", c.robot.trayOriginInToolM, err) ||
        !readArray(r, "robot", "levelTrayInBase", c.robot.levelTrayInBase, err) ||
        !readArray(m, "mocap", "trayOriginM", c.mocap.trayOriginM, err) ||
        !readArray(m, "mocap", "trayXAxis", c.mocap.trayXAxis, err) ||
        !readArray(m, "mocap", "trayYAxis", c.mocap.trayYAxis, err) ||
        !readArray(m, "mocap", "handTrayLevelQuat", c.mocap.handTrayLevelQuat, err) ||
        !readId(m, "ballRigidBodyId", c.mocap.ballRigidBodyId, err) ||
        !readId(m, "ballMarkerId", c.mocap.ballMarkerId, err) ||
        !readId(m, "handTrayRigidBodyId", c.mocap.handTrayRigidBodyId, err)) {
        return std::nullopt;
    }
    if (!readExpertHandTray(m, c.mocap, err)) {
        return std::nullopt;
    }
    Mat3 axes;
    if (!c.mocap.trayAxes(axes)) {
        *err = QStringLiteral("calibration: \"mocap.trayXAxis\" and \"mocap.trayYAxis\" must be "
                              "non-zero and not parallel");
        return std::nullopt;
    }
    if (isZeroQuat(c.mocap.handTrayLevelQuat)) {
        *err = QStringLiteral("calibration: \"mocap.handTrayLevelQuat\" is zero; capture the hand "
                              "tray's level pose again");
        return std::nullopt;
    }
    if (c.mocap.ballRigidBodyId < 0 && c.mocap.ballMarkerId < 0) {
        *err = QStringLiteral("calibration: neither \"mocap.ballRigidBodyId\" nor "
                              "\"mocap.ballMarkerId\" names the ball");
        return std::nullopt;
    }
    return c;
}

bool RigCalibration::save(const QString& path, QString* error) const {
    QSaveFile file(path);
    if (!file.open(QIODevice::WriteOnly)) {
        if (error) {
            *error =
                QStringLiteral("calibration: cannot write %1: %2").arg(path, file.errorString());
        }
        return false;
    }
    file.write(QJsonDocument(toJson()).toJson(QJsonDocument::Indented));
    if (!file.commit()) {
        if (error) {
            *error =
                QStringLiteral("calibration: cannot write %1: %2").arg(path, file.errorString());
        }
        return false;
    }
    return true;
}

std::optional<RigCalibration> RigCalibration::load(const QString& path, QString* error) {
    QFile file(path);
    if (!file.open(QIODevice::ReadOnly)) {
        if (error) {
            *error =
                QStringLiteral("calibration: cannot open %1: %2").arg(path, file.errorString());
        }
        return std::nullopt;
    }
    const QByteArray text = file.readAll();
    QJsonParseError parseError;
    const QJsonDocument doc = QJsonDocument::fromJson(text, &parseError);
    if (doc.isNull() || !doc.isObject()) {
        if (error) {
            *error = QStringLiteral("calibration: %1 is not a JSON object (%2 at byte %3)")
                         .arg(path, parseError.errorString())
                         .arg(parseError.offset);
        }
        return std::nullopt;
    }
    if (const auto duplicate = base::findDuplicateKey(text)) {
        if (error) {
            *error = QStringLiteral("calibration: %1: the key %2 appears twice in its object (byte "
                                    "%3): remove one, so that no value is silently dropped")
                         .arg(path, duplicate->path)
                         .arg(duplicate->offset);
        }
        return std::nullopt;
    }
    QString why;
    auto c = fromJson(doc.object(), &why);
    if (!c && error) {
        *error = QStringLiteral("%1 (in %2)").arg(why, path);
    }
    return c;
}

MocapTrayCalibration mocapCalibrationFromPoints(const Vec3& centre, const Vec3& onXAxis,
                                                const Vec3& onYAxis,
                                                const MocapTrayCalibration& base) {
    MocapTrayCalibration c = base;
    c.trayOriginM = centre;
    c.trayXAxis = {onXAxis[0] - centre[0], onXAxis[1] - centre[1], onXAxis[2] - centre[2]};
    c.trayYAxis = {onYAxis[0] - centre[0], onYAxis[1] - centre[1], onYAxis[2] - centre[2]};
    return c;
}

} // namespace cotilt::robot
