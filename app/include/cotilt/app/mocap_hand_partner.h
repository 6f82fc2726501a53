#pragma once
// The person on the rig: the hand tray Motive sees. Its tilt drives the y axis
// inside the rig's motion loop (tele-operation, every 8 ms), so the control
// loop's question is answered there and this partner only names the person in
// the records ("mocap", as cotilt-run --partner mocap and the GUI's "Person's
// hand tray" do). One class for the engine, cotilt-run and the GUI.

#include "cotilt/app/partner.h"

namespace cotilt::app {

class MocapHandPartner : public Partner {
public:
    QString name() const override { return QStringLiteral("mocap"); }
    TrayAxis axis() const override { return TrayAxis::Y; }
    bool isPerson() const override { return true; }
    double command(const sim::Observation&, int) override { return 0.0; }
};

} // namespace cotilt::app
