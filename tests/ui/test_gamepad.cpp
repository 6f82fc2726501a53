// The gamepad as the person's input, without a gamepad: SDL's virtual
// joystick driver stands in for the device (a game controller, read through
// its left stick, and a plain joystick, read through axis 0). What reaches the
// KeyboardPartner the control loop reads: the dead zone, the scale beyond it,
// a second device chosen by index, and a disconnect (held level, reported).

#include "gamepad_input.h"

#include "cotilt/app/keyboard_partner.h"

#include <SDL2/SDL.h>

#include <QSignalSpy>
#include <QtTest>

#include <cmath>
#include <memory>

using namespace cotilt;
using namespace cotilt::ui;

namespace {

// The value GamepadInput should give for a raw axis reading.
double expectedCommand(int raw) {
    const double v = raw / 32767.0, dz = GamepadInput::kDeadZone;
    return std::abs(v) < dz ? 0.0 : std::copysign((std::abs(v) - dz) / (1 - dz), v);
}

// A virtual device attached for one test; detached at the end unless the test did.
struct VirtualPad {
    explicit VirtualPad(SDL_JoystickType type) {
        index = SDL_JoystickAttachVirtual(type, 6, 15, 0);
        if (index >= 0)
            joystick = SDL_JoystickOpen(index);
    }
    ~VirtualPad() { detach(); }
    void setAxis(int axis, int value) { SDL_JoystickSetVirtualAxis(joystick, axis, Sint16(value)); }
    int deviceIndex() const {
        // Device indices shift when another device goes; find ours by instance.
        const SDL_JoystickID id = SDL_JoystickInstanceID(joystick);
        for (int i = 0; i < SDL_NumJoysticks(); ++i)
            if (SDL_JoystickGetDeviceInstanceID(i) == id)
                return i;
        return -1;
    }
    void detach() {
        if (!joystick)
            return;
        const int i = deviceIndex();
        SDL_JoystickClose(joystick);
        joystick = nullptr;
        if (i >= 0)
            SDL_JoystickDetachVirtual(i);
    }
    int index = -1;
    SDL_Joystick* joystick = nullptr;
};

} // namespace

class TestGamepad : public QObject {
    Q_OBJECT

private slots:
    void initTestCase() {
        // Held for the whole test, so GamepadInput's close() does not take the
        // virtual devices down with the subsystem.
        QVERIFY2(SDL_InitSubSystem(SDL_INIT_JOYSTICK | SDL_INIT_GAMECONTROLLER) == 0,
                 SDL_GetError());
    }
    void cleanupTestCase() { SDL_QuitSubSystem(SDL_INIT_JOYSTICK | SDL_INIT_GAMECONTROLLER); }

    void withoutADeviceTheExperimenterIsTold() {
        QCOMPARE(SDL_NumJoysticks(), 0);
        auto partner = std::make_shared<app::KeyboardPartner>();
        GamepadInput input(partner);
        QString error;
        QVERIFY(!input.open(&error));
        QVERIFY2(error.contains("No gamepad is connected"), qPrintable(error));
        QVERIFY2(error.contains("keyboard"), qPrintable(error));
    }

    void theStickDrivesThePartner_data() {
        QTest::addColumn<int>("type");
        QTest::addColumn<bool>("controller");
        QTest::newRow("game controller, left stick")
            << int(SDL_JOYSTICK_TYPE_GAMECONTROLLER) << true;
        QTest::newRow("joystick, axis 0") << int(SDL_JOYSTICK_TYPE_FLIGHT_STICK) << false;
    }
    void theStickDrivesThePartner() {
        QFETCH(int, type);
        QFETCH(bool, controller);
        VirtualPad pad{SDL_JoystickType(type)};
        QVERIFY2(pad.joystick, SDL_GetError());
        QCOMPARE(bool(SDL_IsGameController(pad.index)), controller);
        auto partner = std::make_shared<app::KeyboardPartner>();
        GamepadInput input(partner);
        QString error;
        QVERIFY2(input.open(&error), qPrintable(error));
        QVERIFY2(!input.deviceName().isEmpty(), "the device has no name");

        pad.setAxis(0, 32767); // full right: +1
        QTRY_COMPARE_WITH_TIMEOUT(partner->currentCommand(), 1.0, 2000);
        pad.setAxis(0, 1500); // inside the dead zone (0.046 < 0.08): back to level
        QTRY_COMPARE_WITH_TIMEOUT(partner->currentCommand(), 0.0, 2000);
        pad.setAxis(0, -16384); // half left, rescaled beyond the dead zone
        const double half = expectedCommand(-16384);
        QVERIFY(half < -0.4 && half > -0.5);
        QTRY_VERIFY_WITH_TIMEOUT(std::abs(partner->currentCommand() - half) < 1e-12, 2000);
        pad.setAxis(1, 32767); // another axis moves nothing
        QTest::qWait(50);
        QVERIFY(std::abs(partner->currentCommand() - half) < 1e-12);

        // Unplugged mid-session: held level, and the experimenter is told which one.
        QSignalSpy lost(&input, &GamepadInput::disconnected);
        const QString name = input.deviceName();
        pad.detach();
        QTRY_COMPARE_WITH_TIMEOUT(lost.count(), 1, 2000);
        QCOMPARE(partner->currentCommand(), 0.0);
        const QString message = lost.at(0).at(0).toString();
        QVERIFY2(message.contains(name) && message.contains("was disconnected"),
                 qPrintable(message));
        QTest::qWait(50);
        QCOMPARE(lost.count(), 1); // once, not at every poll
    }

    void aSecondGamepadIsTheOtherPersons() {
        // The human-human partner's input opens from index 1: the second device,
        // whichever the first is.
        VirtualPad first{SDL_JOYSTICK_TYPE_GAMECONTROLLER},
            second{SDL_JOYSTICK_TYPE_GAMECONTROLLER};
        QVERIFY2(first.joystick && second.joystick, SDL_GetError());
        auto a = std::make_shared<app::KeyboardPartner>(),
             b = std::make_shared<app::KeyboardPartner>();
        GamepadInput inputA(a), inputB(b);
        QString error;
        QVERIFY2(inputA.open(&error, 0), qPrintable(error));
        QVERIFY2(inputB.open(&error, 1), qPrintable(error));
        first.setAxis(0, 32767);
        second.setAxis(0, -32767);
        QTRY_COMPARE_WITH_TIMEOUT(a->currentCommand(), 1.0, 2000);
        QTRY_COMPARE_WITH_TIMEOUT(b->currentCommand(), -1.0, 2000);

        // With one device only, a second input finds none.
        second.detach();
        QTRY_VERIFY_WITH_TIMEOUT(b->currentCommand() == 0.0, 2000);
        GamepadInput inputC(std::make_shared<app::KeyboardPartner>());
        QVERIFY(!inputC.open(&error, 1));
        QVERIFY2(error.contains("No gamepad is connected"), qPrintable(error));
    }
};

QTEST_GUILESS_MAIN(TestGamepad)
#include "test_gamepad.moc"
