#pragma once
// The person on the rig: the hand tray Motive sees. Its tilt drives the y axis
// inside the rig's motion loop (tele-operation, every 8 ms), so the control
// loop's question is answered there and this partner only names the person in
// the records ("mocap", as cotilt-run --partner mocap does).

#include "cotilt/app/partner.h"

namespace cotilt::ui {

class HandTrayPartner : public app::Partner {
public:
    QString name() const override { return QStringLiteral("mocap"); }
    app::TrayAxis axis() const override { return app::TrayAxis::Y; }
    bool isPerson() const override { return true; }
    double command(const sim::Observation&, int) override { return 0.0; }
};

} // namespace cotilt::ui
