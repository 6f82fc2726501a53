#pragma once
// One study's calibration of the rig, saved as JSON beside the study: where
// the tray sits on the arm, and the tray frame and tracked objects as the
// motion-capture system sees them. Loading reports the first bad field by
// name; saving is atomic (a crash leaves the old file).
//
// {
//   "format": "cotilt-rig-calibration", "version": 1,
//   "study": "pilot-2026", "created": "2026-12-14T17:00:00Z",
//   "robot": { "trayRotationInTool": [rx, ry, rz], "trayOriginInToolM": [x, y, z],
//              "levelTrayInBase": [rx, ry, rz] },
//   "mocap": { "trayOriginM": [x, y, z], "trayXAxis": [x, y, z], "trayYAxis": [x, y, z],
//              "ballRigidBodyId": -1, "ballMarkerId": 5, "handTrayRigidBodyId": 2,
//              "handTrayLevelQuat": [qx, qy, qz, qw] }
// }

#include "cotilt/robot/mocap_tray_calibration.h"
#include "cotilt/robot/tool_tray_calibration.h"

#include <QJsonObject>
#include <QString>

#include <optional>

namespace cotilt::robot {

struct RigCalibration {
    QString study;
    QString created; // ISO 8601, UTC
    ToolTrayCalibration robot;
    MocapTrayCalibration mocap;

    QJsonObject toJson() const;
    // Empty optional and *error set (naming the field) when the object is not
    // a valid calibration.
    static std::optional<RigCalibration> fromJson(const QJsonObject& json, QString* error);

    bool save(const QString& path, QString* error) const;
    static std::optional<RigCalibration> load(const QString& path, QString* error);
};

// The tray frame from three points measured with a marker: the tray centre,
// a point on its +x edge and one on its +y edge (Motive world, m).
MocapTrayCalibration mocapCalibrationFromPoints(const Vec3& centre, const Vec3& onXAxis,
                                                const Vec3& onYAxis,
                                                const MocapTrayCalibration& base = {});

} // namespace cotilt::robot
