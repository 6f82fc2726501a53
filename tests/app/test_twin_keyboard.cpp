// cotilt-twin --partner keyboard (issue 6: the hand tray "moved by a simulated
// person ... or by the keyboard"). The key decoder and the hand's model as
// units; then the real cotilt-twin binary, its stdin a pipe or a terminal (a
// pty), keys written to it and its NatNet frames received with robot/'s
// client: each key turns the hand tray the right way, space levels it, a burst
// of 1,000 presses keeps it within the layout's limit and rate, q ends it
// with exit 0, and a terminal is put back as it was on every way out. Bad
// options are named.

#include "cotilt/robot/mocap_tray_calibration.h"
#include "cotilt/robot/natnet_client.h"
#include "cotilt/sim/layout.h"
#include "keyboard_hand.h"
#include "raw_terminal.h"
#include "test_twin_support.h"

#include <QProcess>
#include <QRegularExpression>
#include <QtTest>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <fcntl.h>
#include <stdexcept>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <termios.h>
#include <unistd.h>

using namespace cotilt;
using twin::HandKey;

namespace {

using Keys = std::vector<HandKey>;

// The paper layout's numbers (resources/layouts/paper.json), which the
// binary's hand follows.
const sim::Layout& paper() {
    static const sim::Layout L = testing::paperLayout();
    return L;
}

// A pseudo-terminal: the master end is the test's keyboard and screen.
struct Pty {
    int master = -1;
    int slave = -1;
    Pty() {
        master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
        if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) {
            throw std::runtime_error("no pty");
        }
        slave = ::open(::ptsname(master), O_RDWR | O_NOCTTY | O_CLOEXEC);
        if (slave < 0) {
            throw std::runtime_error("cannot open the pty's slave");
        }
        ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
        const winsize wide{40, 160, 0, 0}; // the whole status line
        ::ioctl(master, TIOCSWINSZ, &wide);
    }
    ~Pty() {
        ::close(slave);
        ::close(master);
    }
    termios mode() const {
        termios t{};
        ::tcgetattr(slave, &t);
        return t;
    }
    QByteArray drain() {
        QByteArray out;
        char b[4096];
        ssize_t n = 0;
        while ((n = ::read(master, b, sizeof b)) > 0) {
            out.append(b, n);
        }
        return out;
    }
};

bool sameMode(const termios& a, const termios& b) {
    return a.c_iflag == b.c_iflag && a.c_oflag == b.c_oflag && a.c_lflag == b.c_lflag &&
           a.c_cflag == b.c_cflag && a.c_cc[VMIN] == b.c_cc[VMIN] && a.c_cc[VTIME] == b.c_cc[VTIME];
}

bool echoing(const termios& t) {
    return (t.c_lflag & ECHO) != 0 && (t.c_lflag & ICANON) != 0;
}

// The cotilt-twin binary on free ports with --partner keyboard, its stdin a
// pipe or a pty (then stderr too), and a NatNet client watching the hand.
class KeyboardTwin {
public:
    explicit KeyboardTwin(Pty* pty = nullptr)
        : m_pty(pty) {
        if (m_pty) {
            const int slave = m_pty->slave;
            m_process.setChildProcessModifier([slave] {
                ::dup2(slave, STDIN_FILENO);
                ::dup2(slave, STDERR_FILENO);
                const rlimit noCore{0, 0};
                ::setrlimit(RLIMIT_CORE, &noCore);
            });
        }
        m_process.start(COTILT_TWIN_BINARY,
                        {"--partner", "keyboard", "--ur-port", "0", "--script-port", "0",
                         "--natnet-port", "0", "--noise", "0"});
    }
    ~KeyboardTwin() {
        m_client.stop();
        if (m_process.state() != QProcess::NotRunning) {
            m_process.kill();
            m_process.waitForFinished(5000);
        }
    }

    QProcess& process() { return m_process; }
    QByteArray& output() { return m_output; }

    // Reads the startup line for the NatNet port and connects.
    bool connect() {
        static const QRegularExpression portLine("command port (\\d+)");
        QRegularExpressionMatch m;
        const bool found = QTest::qWaitFor(
            [&] {
                readOutput();
                m = portLine.match(QString::fromUtf8(m_output));
                return m.hasMatch() || m_process.state() == QProcess::NotRunning;
            },
            10000);
        if (!found || !m.hasMatch()) {
            qWarning("no startup line: %s", m_output.constData());
            return false;
        }
        robot::NatNetClientSettings ns;
        ns.server = QHostAddress::LocalHost;
        ns.commandPort = static_cast<quint16>(m.captured(1).toUInt());
        ns.dataPort = 0;
        ns.localAddress = QHostAddress::LocalHost;
        ns.connectRetryMs = 100;
        QObject::connect(&m_client, &robot::NatNetClient::frameReceived, &m_client,
                         [this](const robot::NatNetFrameSample& s) { onFrame(s.frame); });
        QString why;
        if (!m_client.start(ns, &why)) {
            qWarning("NatNet client: %s", qPrintable(why));
            return false;
        }
        return QTest::qWaitFor([this] { return m_frames > 10; }, 10000);
    }

    void send(const QByteArray& bytes) {
        if (m_pty) {
            QCOMPARE(::write(m_pty->master, bytes.constData(), static_cast<size_t>(bytes.size())),
                     static_cast<ssize_t>(bytes.size()));
        } else {
            m_process.write(bytes);
            m_process.waitForBytesWritten(1000);
        }
    }

    // Sends the bytes and waits until the hand has come to rest at target,
    // every frame on the way having turned it towards the target.
    bool pressAndSettle(const QByteArray& bytes, double target) {
        const double before = m_tilt;
        const double direction = target > before ? 1.0 : (target < before ? -1.0 : 0.0);
        m_wrongWay = 0;
        m_wayDirection = direction;
        send(bytes);
        const bool settled = QTest::qWaitFor(
            [&] {
                readOutput();
                return std::abs(m_tilt - target) < 1e-5;
            },
            5000);
        m_wayDirection = 0.0;
        if (!settled || m_wrongWay > 0) {
            qWarning("from %.5f towards %.5f: at %.5f, %d frame(s) the wrong way", before, target,
                     m_tilt, m_wrongWay);
        }
        return settled && m_wrongWay == 0;
    }

    bool finished(int timeoutMs = 5000) {
        return QTest::qWaitFor(
            [&] {
                readOutput();
                return m_process.state() == QProcess::NotRunning;
            },
            timeoutMs);
    }

    void readOutput() { m_output += m_pty ? m_pty->drain() : m_process.readAllStandardError(); }

    double tilt() const { return m_tilt; }
    double maxAbsTilt() const { return m_maxAbs; }
    double maxRate() const { return m_maxRate; }
    void resetExtremes() {
        m_maxAbs = std::abs(m_tilt);
        m_maxRate = 0.0;
    }

private:
    void onFrame(const robot::NatNetFrame& f) {
        for (const auto& rb : f.rigidBodies) {
            if (rb.id != robot::MocapTrayCalibration{}.handTrayRigidBodyId) {
                continue;
            }
            const std::array<double, 4> q{rb.orientation[0], rb.orientation[1], rb.orientation[2],
                                          rb.orientation[3]};
            const double tilt = robot::MocapTrayCalibration{}.handTilt(q).yRad;
            if (m_frames > 0 && f.timestampS > m_lastTimeS) {
                m_maxRate =
                    std::max(m_maxRate, std::abs(tilt - m_tilt) / (f.timestampS - m_lastTimeS));
            }
            if (m_wayDirection != 0.0 && (tilt - m_tilt) * m_wayDirection < -1e-6) {
                ++m_wrongWay;
            }
            m_tilt = tilt;
            m_lastTimeS = f.timestampS;
            m_maxAbs = std::max(m_maxAbs, std::abs(tilt));
            ++m_frames;
        }
    }

    Pty* m_pty;
    QProcess m_process;
    robot::NatNetClient m_client;
    QByteArray m_output;
    int m_frames = 0;
    double m_tilt = 0.0, m_lastTimeS = 0.0, m_maxAbs = 0.0, m_maxRate = 0.0;
    double m_wayDirection = 0.0;
    int m_wrongWay = 0;
};

} // namespace

class TestTwinKeyboard : public QObject {
    Q_OBJECT

private slots:
    void initTestCase() { qRegisterMetaType<robot::NatNetFrameSample>(); }

    // --- the key decoder ---

    void decoderReadsTheKeys() {
        twin::KeyDecoder d;
        QCOMPARE(d.feed("adAD +=-_qQ"),
                 (Keys{HandKey::TiltLeft, HandKey::TiltRight, HandKey::TiltLeft, HandKey::TiltRight,
                       HandKey::Level, HandKey::StepUp, HandKey::StepUp, HandKey::StepDown,
                       HandKey::StepDown, HandKey::Quit, HandKey::Quit}));
        // Arrows as CSI (normal cursor mode), SS3 (application mode) and with
        // a modifier (Ctrl-→ is ESC [ 1 ; 5 C).
        QCOMPARE(d.feed("\x1b[D\x1b[C\x1bOD\x1bOC\x1b[1;5C"),
                 (Keys{HandKey::TiltLeft, HandKey::TiltRight, HandKey::TiltLeft, HandKey::TiltRight,
                       HandKey::TiltRight}));
        QCOMPARE(d.feed("\x03"), Keys{HandKey::Quit});
        QCOMPARE(d.feed("\x04"), Keys{HandKey::Quit});
        QVERIFY(!d.pending());
    }

    void decoderFinishesSequencesSplitAcrossReads() {
        const std::string stream = "\x1b[Cd\x1bOD\x1b[1;5D \x1b[C\x1b\x1b[D+a\x1b[3~d";
        const Keys whole = twin::KeyDecoder().feed(stream);
        QCOMPARE(whole,
                 (Keys{HandKey::TiltRight, HandKey::TiltRight, HandKey::TiltLeft, HandKey::TiltLeft,
                       HandKey::Level, HandKey::TiltRight, HandKey::TiltLeft, HandKey::StepUp,
                       HandKey::TiltLeft, HandKey::TiltRight}));
        // Cut once anywhere, and byte by byte: the same keys.
        for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
            twin::KeyDecoder d;
            Keys keys = d.feed(std::string_view(stream).substr(0, cut));
            const Keys rest = d.feed(std::string_view(stream).substr(cut));
            keys.insert(keys.end(), rest.begin(), rest.end());
            QVERIFY2(keys == whole, qPrintable(QStringLiteral("cut at %1").arg(cut)));
        }
        twin::KeyDecoder d;
        Keys keys;
        for (const char c : stream) {
            const Keys k = d.feed(std::string_view(&c, 1));
            keys.insert(keys.end(), k.begin(), k.end());
        }
        QCOMPARE(keys, whole);
        // A sequence still open says so, and its end arrives later.
        twin::KeyDecoder e;
        QVERIFY(e.feed("\x1b").empty());
        QVERIFY(e.pending());
        QVERIFY(e.feed("[").empty());
        QCOMPARE(e.feed("D"), Keys{HandKey::TiltLeft});
        QVERIFY(!e.pending());
    }

    void decoderIgnoresGarbage() {
        twin::KeyDecoder d;
        // Other keys, UTF-8, ↑ ↓, other sequences, CR/LF, DEL, tab, NUL: only
        // the space counts.
        const char garbage[] = "xyz 9\xc3\xa9\xff\x80\x1b[A\x1b[B\x1bOA\x1b[5~\x1b[200~\r\n\x7f\t";
        QCOMPARE(d.feed(std::string_view(garbage, sizeof garbage)), Keys{HandKey::Level});
        QVERIFY(!d.pending());
        // A CSI sequence too long to be a key is read to its end and dropped.
        QVERIFY(d.feed("\x1b[" + std::string(40, '1') + "D").empty());
        QCOMPARE(d.feed("d"), Keys{HandKey::TiltRight});
        // A lone ESC is dropped, the byte after it read as itself.
        QCOMPARE(d.feed("\x1b"
                        "a"),
                 Keys{HandKey::TiltLeft});
        // A control byte breaks a sequence off and counts: Ctrl-C still quits.
        QCOMPARE(d.feed("\x1b[1\x03"), Keys{HandKey::Quit});
        QCOMPARE(d.feed("\x1b[1\x1b[C"), Keys{HandKey::TiltRight});
        QVERIFY(!d.pending());
    }

    // --- the hand's model ---

    void keysMoveATargetWithinTheLimit() {
        twin::KeyboardHand h(0.1, 0.2);
        QCOMPARE(h.targetRad(), 0.0);
        QVERIFY(std::abs(h.stepRad() - 0.02) < 1e-12);
        h.press(HandKey::TiltRight);
        h.press(HandKey::TiltRight);
        QVERIFY(std::abs(h.targetRad() - 0.04) < 1e-12);
        h.press(HandKey::TiltLeft);
        QVERIFY(std::abs(h.targetRad() - 0.02) < 1e-12);
        h.press(HandKey::Level);
        QCOMPARE(h.targetRad(), 0.0);
        for (int i = 0; i < 1000; ++i) {
            h.press(HandKey::TiltLeft);
            QVERIFY(h.targetRad() >= -0.1);
        }
        QCOMPARE(h.targetRad(), -0.1);
        // The step ladder: limit/40 .. limit/2, clamped at both ends.
        for (int i = 0; i < 10; ++i) {
            h.press(HandKey::StepUp);
        }
        QVERIFY(std::abs(h.stepRad() - 0.05) < 1e-12);
        for (int i = 0; i < 10; ++i) {
            h.press(HandKey::StepDown);
        }
        QVERIFY(std::abs(h.stepRad() - 0.0025) < 1e-12);
        h.press(HandKey::TiltRight);
        QVERIFY(std::abs(h.targetRad() + 0.0975) < 1e-12);
        h.press(HandKey::Quit); // not the hand's business
        QVERIFY(std::abs(h.targetRad() + 0.0975) < 1e-12);
    }

    void theHandTurnsAtTheLayoutsRate() {
        twin::KeyboardHand h(0.1, 0.2);
        for (int i = 0; i < 5; ++i) {
            h.press(HandKey::TiltRight);
        }
        double hand = 0.0;
        int frames = 0;
        while (hand < 0.1 - 1e-12) {
            const double next = h.follow(hand, 1.0 / 120);
            QVERIFY(next - hand <= 0.2 / 120 + 1e-12);
            QVERIFY(next > hand);
            hand = next;
            ++frames;
        }
        QCOMPARE(frames, 60);               // 0.1 rad at 0.2 rad/s: 0.5 s
        QCOMPARE(h.follow(hand, 1.0), 0.1); // at the target it stays
        QCOMPARE(h.follow(0.5, 0.0), 0.1);  // never past the limit
        QCOMPARE(h.follow(0.05, -1.0), 0.05);
    }

    // --- the terminal's mode ---

    void rawModeIsPutBackWhenAnExceptionUnwinds() {
        Pty pty;
        const termios before = pty.mode();
        QVERIFY(echoing(before));
        try {
            twin::RawTerminal raw(pty.slave);
            QVERIFY(raw.active());
            const termios during = pty.mode();
            QVERIFY((during.c_lflag & (ECHO | ICANON | ISIG)) == 0);
            QVERIFY((during.c_oflag & OPOST) != 0); // "\n" still begins a line
            twin::RawTerminal second(pty.slave);    // one at a time
            QVERIFY(!second.active());
            throw std::runtime_error("boom");
        } catch (const std::runtime_error&) {
        }
        QVERIFY(sameMode(pty.mode(), before));
        int fds[2];
        QCOMPARE(::pipe(fds), 0);
        QVERIFY(!twin::RawTerminal(fds[0]).active()); // not a terminal: nothing
        ::close(fds[0]);
        ::close(fds[1]);
    }

    // --- through the rig: keys → hand tray → tele-operation → the tray ---

    void theRigsTrayFollowsTheKeysAboutY() {
        twin::TwinSettings s;
        s.layout = testing::paperLayout();
        s.partner = "keyboard";
        s.markerNoiseM = 0.0;
        testing::InProcessTwin twin(s);
        robot::RigEnvironment rig(twin.rigSettings(true), 3);
        const sim::Observation start = rig.reset();
        QVERIFY(std::abs(start.tiltY) < 0.005);
        const auto press = [&](HandKey k, int times) {
            for (int i = 0; i < times; ++i) {
                twin.server().pressKey(k);
            }
        };
        // Steps (the person's axis comes from the hand tray) until done(r), at
        // most maxSteps; the result of the last.
        const auto stepUntil = [&](auto done, int maxSteps) {
            sim::StepResult r;
            for (int i = 0; i < maxSteps; ++i) {
                r = rig.step(0.0, 0.0);
                if (r.fault || done(r)) {
                    break;
                }
            }
            return r;
        };
        // → three times: the hand to +0.06 rad, the tray after it (rate = 5 ·
        // (hand − tray) · 0.2 rad/s, so within 1/e in 1 s), the ball to +x.
        press(HandKey::TiltRight, 3);
        sim::StepResult r =
            stepUntil([](const sim::StepResult& r) { return r.observation.tiltY > 0.05; }, 25);
        QVERIFY2(!r.fault, r.faultReason.c_str());
        QVERIFY2(r.observation.tiltY > 0.05, qPrintable(QString::number(r.observation.tiltY)));
        QVERIFY2(r.observation.tiltY < 0.06 + 0.005,
                 qPrintable(QString::number(r.observation.tiltY)));
        QVERIFY(std::abs(r.observation.tiltX) < 0.005);
        QVERIFY(std::abs(twin.server().status().handTiltY - 0.06) < 1e-9);
        r = stepUntil([&](const sim::StepResult& r) { return r.observation.ballVx > 0.01; }, 25);
        QVERIFY2(r.observation.ballVx > 0.01, qPrintable(QString::number(r.observation.ballVx)));
        // Space, then ← three times: the tray the other way, the ball to −x.
        press(HandKey::Level, 1);
        press(HandKey::TiltLeft, 3);
        r = stepUntil([](const sim::StepResult& r) { return r.observation.tiltY < -0.05; }, 40);
        QVERIFY2(!r.fault, r.faultReason.c_str());
        QVERIFY2(r.observation.tiltY < -0.05, qPrintable(QString::number(r.observation.tiltY)));
        QVERIFY(std::abs(twin.server().status().handTargetY + 0.06) < 1e-9);
        r = stepUntil([&](const sim::StepResult& r) { return r.observation.ballVx < -0.01; }, 25);
        QVERIFY2(r.observation.ballVx < -0.01, qPrintable(QString::number(r.observation.ballVx)));
    }

    // --- the binary ---

    void keysTurnTheHandTrayFromAPipe() {
        KeyboardTwin twin;
        QVERIFY(twin.connect());
        QVERIFY(std::abs(twin.tilt()) < 1e-6);       // level at the start
        const double s = 0.2 * paper().tiltLimitRad; // the first step: limit/5
        QVERIFY(twin.pressAndSettle("d", s));        // d: up (the ball to +x)
        QVERIFY(twin.pressAndSettle("d", 2 * s));
        QVERIFY(twin.pressAndSettle("a", s)); // a: down
        // ← with its escape sequence cut over three writes.
        twin.send("\x1b");
        QTest::qWait(50);
        twin.send("[");
        QTest::qWait(50);
        QVERIFY(twin.pressAndSettle("D", 0.0));
        QVERIFY(twin.pressAndSettle("\x1b[D", -s));
        QVERIFY(twin.pressAndSettle("\x1bOC\x1b[C", s));  // → twice, SS3 and CSI
        QVERIFY(twin.pressAndSettle("ddxyz\xff", 3 * s)); // garbage ignored
        QVERIFY(twin.pressAndSettle(" ", 0.0));           // space: level
        // + : the next step up the ladder (limit/2); - - : limit/10.
        QVERIFY(twin.pressAndSettle("+a", -0.5 * paper().tiltLimitRad));
        QVERIFY(twin.pressAndSettle("--d", -0.4 * paper().tiltLimitRad));
        QVERIFY(twin.pressAndSettle(" ", 0.0));
        twin.send("q");
        QVERIFY(twin.finished());
        QCOMPARE(twin.process().exitStatus(), QProcess::NormalExit);
        QCOMPARE(twin.process().exitCode(), 0);
    }

    void aBurstOfPressesStaysWithinTheLimitAndRate() {
        const double limit = paper().tiltLimitRad;
        const double rate = paper().maxTiltRateRadPerS;
        KeyboardTwin twin;
        QVERIFY(twin.connect());
        twin.resetExtremes();
        QVERIFY(twin.pressAndSettle(QByteArray(1000, 'd'), limit));
        QVERIFY2(twin.maxAbsTilt() <= limit + 1e-6, qPrintable(QString::number(twin.maxAbsTilt())));
        QByteArray lefts;
        for (int i = 0; i < 1000; ++i) {
            lefts += "\x1b[D";
        }
        QElapsedTimer clock;
        clock.start();
        QVERIFY(twin.pressAndSettle(lefts, -limit));
        // From +limit to −limit at no more than the layout's rate: ≥ 1 s.
        QVERIFY2(clock.elapsed() >= 1000.0 * 2 * limit / rate - 50,
                 qPrintable(QString::number(clock.elapsed())));
        QVERIFY2(twin.maxAbsTilt() <= limit + 1e-6, qPrintable(QString::number(twin.maxAbsTilt())));
        QVERIFY2(twin.maxRate() <= rate * 1.001, qPrintable(QString::number(twin.maxRate())));
        QVERIFY2(twin.maxRate() >= rate * 0.9, qPrintable(QString::number(twin.maxRate())));
        twin.send(QByteArray(500, 'd') + " q");
        QVERIFY(twin.finished());
        QCOMPARE(twin.process().exitCode(), 0);
        QVERIFY(twin.maxAbsTilt() <= limit + 1e-6);
    }

    void onATerminalRawModeAndAStatusLine() {
        Pty pty;
        const termios before = pty.mode();
        KeyboardTwin twin(&pty);
        QVERIFY(twin.connect());
        QVERIFY(QTest::qWaitFor([&] { return !echoing(pty.mode()); }, 5000));
        const termios during = pty.mode();
        QVERIFY((during.c_lflag & (ECHO | ICANON | ISIG)) == 0);
        QVERIFY(twin.pressAndSettle("d", 0.2 * paper().tiltLimitRad));
        // The status line: the hand, its target and step, the ball, the links.
        QVERIFY(QTest::qWaitFor(
            [&] {
                twin.readOutput();
                return twin.output().contains("\rhand +0.020 -> +0.020 rad (step 0.02) | ball ");
            },
            3000));
        QVERIFY(twin.output().contains("NatNet 1"));
        twin.send("q");
        QVERIFY(twin.finished());
        QCOMPARE(twin.process().exitCode(), 0);
        QVERIFY(sameMode(pty.mode(), before));
    }

    void theTerminalIsPutBackOnEveryWayOut_data() {
        QTest::addColumn<QByteArray>("keys");
        QTest::addColumn<int>("sig");
        QTest::addColumn<bool>("crash");
        QTest::newRow("Ctrl-C") << QByteArray("\x03") << 0 << false;
        QTest::newRow("SIGINT") << QByteArray() << SIGINT << false;
        QTest::newRow("SIGTERM") << QByteArray() << SIGTERM << false;
        QTest::newRow("SIGHUP") << QByteArray() << SIGHUP << false;
        QTest::newRow("SIGABRT") << QByteArray() << SIGABRT << true;
        QTest::newRow("SIGSEGV") << QByteArray() << SIGSEGV << true;
        QTest::newRow("SIGTSTP, SIGCONT, q") << QByteArray("q") << SIGTSTP << false;
    }

    void theTerminalIsPutBackOnEveryWayOut() {
        QFETCH(QByteArray, keys);
        QFETCH(int, sig);
        QFETCH(bool, crash);
        Pty pty;
        const termios before = pty.mode();
        KeyboardTwin twin(&pty);
        QVERIFY(QTest::qWaitFor(
            [&] {
                twin.readOutput();
                return twin.output().contains("command port") && !echoing(pty.mode());
            },
            10000));
        const auto pid = static_cast<pid_t>(twin.process().processId());
        if (sig == SIGTSTP) {
            // Stopped: the shell gets its terminal back; continued: raw again.
            QCOMPARE(::kill(pid, SIGTSTP), 0);
            QVERIFY(QTest::qWaitFor([&] { return sameMode(pty.mode(), before); }, 5000));
            QCOMPARE(::kill(pid, SIGCONT), 0);
            QVERIFY(QTest::qWaitFor([&] { return !echoing(pty.mode()); }, 5000));
        } else if (sig != 0) {
            QCOMPARE(::kill(pid, sig), 0);
        }
        if (!keys.isEmpty()) {
            twin.send(keys);
        }
        QVERIFY(twin.finished());
        if (crash) {
            QCOMPARE(twin.process().exitStatus(), QProcess::CrashExit);
        } else {
            QCOMPARE(twin.process().exitStatus(), QProcess::NormalExit);
            QCOMPARE(twin.process().exitCode(), 0);
        }
        QVERIFY(sameMode(pty.mode(), before));
    }

    void badOptionsAreNamed_data() {
        QTest::addColumn<QStringList>("args");
        QTest::addColumn<QString>("named");
        QTest::newRow("unknown option")
            << QStringList{"--partner", "keyboard", "--bogus"} << "unknown option --bogus";
        QTest::newRow("unknown option last") << QStringList{"--bogus"} << "unknown option --bogus";
        QTest::newRow("no value") << QStringList{"--partner"} << "--partner needs a value";
        QTest::newRow("an option for a value")
            << QStringList{"--partner", "--seed", "2"} << "--partner needs a value";
        QTest::newRow("stray argument")
            << QStringList{"keyboard"} << "unexpected argument 'keyboard'";
        QTest::newRow("bad partner") << QStringList{"--partner", "keybored"}
                                     << "--partner keybored: unknown partner profile";
        QTest::newRow("bad port") << QStringList{"--ur-port", "70000"}
                                  << "--ur-port: bad value '70000'";
        QTest::newRow("bad rate") << QStringList{"--ur-rate=7"} << "--ur-rate must be 125 or 500";
        QTest::newRow("bad layout") << QStringList{"--layout", "nowhere"} << "--layout nowhere";
        QTest::newRow("bad fault") << QStringList{"--fault", "melt@1"} << "unknown fault 'melt'";
    }

    void badOptionsAreNamed() {
        QFETCH(QStringList, args);
        QFETCH(QString, named);
        QProcess p;
        p.start(COTILT_TWIN_BINARY,
                QStringList{"--ur-port", "0", "--script-port", "0", "--natnet-port", "0"} + args);
        QVERIFY(p.waitForFinished(10000));
        const QString err = QString::fromUtf8(p.readAllStandardError());
        QVERIFY2(p.exitCode() != 0, qPrintable(err));
        QVERIFY2(err.startsWith("cotilt-twin: ") && err.contains(named), qPrintable(err));
    }

    void helpNamesTheKeyboard() {
        QProcess p;
        p.start(COTILT_TWIN_BINARY, {"--help"});
        QVERIFY(p.waitForFinished(10000));
        QCOMPARE(p.exitCode(), 0);
        const QString out = QString::fromUtf8(p.readAllStandardOutput());
        QVERIFY(out.contains("--partner keyboard"));
        QVERIFY(out.contains("space"));
        QVERIFY(out.contains("max tilt rate"));
    }
};

QTEST_GUILESS_MAIN(TestTwinKeyboard)
#include "test_twin_keyboard.moc"
