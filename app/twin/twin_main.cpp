// cotilt-twin: serves the UR realtime stream, accepts URScript speedl/stopl and
// streams NatNet frames on loopback, all driven by the Box2D tray, so that
// `cotilt-run --backend rig` runs without a robot. Options: --help and
// README.md, "The rig".

#include "twin_server.h"

#include <QCoreApplication>
#include <QSocketNotifier>

#include <csignal>
#include <cstdio>
#include <unistd.h>

using namespace cotilt;

namespace {

const char* kUsage =
    "usage: cotilt-twin [options]\n"
    "A stand-in for the rig on 127.0.0.1: a UR controller (state stream + URScript) and a\n"
    "Motive (NatNet), both driven by the Box2D tray.\n\n"
    "  --layout NAME|FILE     the tray [paper]\n"
    "  --seed S               start position, marker noise, the person's noise [1]\n"
    "  --host ADDRESS         address to serve on [127.0.0.1]\n"
    "  --ur-port P            realtime state stream [30003]\n"
    "  --script-port P        URScript lines (speedl, stopl) [30002]\n"
    "  --ur-rate 125|500      state messages per second [125]\n"
    "  --ur-version 3|5       3: 1060-byte messages (3.2-3.4), 5: 1116 (5.x) [5]\n"
    "  --natnet 3|4           NatNet 3.1 or 4.1 frames [4]\n"
    "  --natnet-port P        NatNet command port; frames go to each client [1510]\n"
    "  --mocap-rate HZ        frames per second [120]\n"
    "  --noise M              std of the ball marker's noise, m [0.0005]\n"
    "  --partner SPEC|none    the simulated person moving the hand tray [intermediate]\n"
    "  --calibration FILE     a rig calibration JSON (as cotilt-run's) [defaults]\n"
    "  --fault SPEC           scheduled fault, repeatable: drop-connection@T, stall@T[+D],\n"
    "                         truncate[@T], corrupt[@T], protective-stop@T[+D], estop@T[+D],\n"
    "                         occlusion@T+D (T, D in seconds from start)\n"
    "  --trace FILE           the true state of every mocap frame as CSV\n"
    "  --help                 this text\n\n"
    "Commands on stdin, one a line: drop | stall [D] | truncate | corrupt | protective-stop [D]\n"
    "| estop [D] | occlude D | clear | quit\n";

QString resourcesDir() {
    const QByteArray env = qgetenv("COTILT_RESOURCES");
    return env.isEmpty() ? QStringLiteral(COTILT_RESOURCES_DIR) : QString::fromLocal8Bit(env);
}

int fail(const QString& message) {
    std::fprintf(stderr, "cotilt-twin: %s\n", qPrintable(message));
    return 2;
}

void onSignal(int) {
    QMetaObject::invokeMethod(QCoreApplication::instance(), "quit", Qt::QueuedConnection);
}

} // namespace

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    twin::TwinSettings s;
    QString layout = "paper";
    const QStringList args = app.arguments().mid(1);
    for (int i = 0; i < args.size(); ++i) {
        const QString& a = args[i];
        if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        }
        if (i + 1 >= args.size()) {
            return fail(QStringLiteral("%1 needs a value (see --help)").arg(a));
        }
        const QString v = args[++i];
        bool ok = true;
        auto port = [&](quint16& out) {
            const uint p = v.toUInt(&ok);
            ok = ok && p <= 65535;
            out = static_cast<quint16>(p);
        };
        if (a == "--layout") {
            layout = v;
        } else if (a == "--seed") {
            s.seed = v.toULongLong(&ok);
        } else if (a == "--host") {
            s.address = QHostAddress(v);
            ok = !s.address.isNull();
        } else if (a == "--ur-port") {
            port(s.urPort);
        } else if (a == "--script-port") {
            port(s.scriptPort);
        } else if (a == "--natnet-port") {
            port(s.natnetPort);
        } else if (a == "--ur-rate") {
            s.urRateHz = v.toInt(&ok);
        } else if (a == "--ur-version") {
            s.urVersion = v.toInt(&ok);
        } else if (a == "--natnet") {
            s.natnetMajor = v.toInt(&ok);
        } else if (a == "--mocap-rate") {
            s.mocapHz = v.toDouble(&ok);
            ok = ok && s.mocapHz >= 120.0 && s.mocapHz <= 1000.0;
        } else if (a == "--noise") {
            s.markerNoiseM = v.toDouble(&ok);
            ok = ok && s.markerNoiseM >= 0.0;
        } else if (a == "--partner") {
            s.partner = v;
        } else if (a == "--calibration") {
            QString why;
            const auto c = robot::RigCalibration::load(v, &why);
            if (!c) {
                return fail(why);
            }
            s.calibration = *c;
        } else if (a == "--fault") {
            QString why;
            const auto f = twin::parseTwinFault(v, &why);
            if (!f) {
                return fail(why);
            }
            s.faults.push_back(*f);
        } else if (a == "--trace") {
            s.tracePath = v;
        } else {
            return fail(QStringLiteral("unknown option %1 (see --help)").arg(a));
        }
        if (!ok) {
            return fail(QStringLiteral("%1: bad value '%2' (see --help)").arg(a, v));
        }
    }
    try {
        s.layout = sim::resolveLayout(layout.toStdString(), resourcesDir().toStdString());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-twin: %s\n", e.what());
        return 3;
    }

    twin::TwinServer server;
    QString error;
    if (!server.start(s, &error)) {
        return fail(error);
    }
    QObject::connect(&server, &twin::TwinServer::faultStarted, [](const QString& name, double t) {
        std::fprintf(stderr, "cotilt-twin: fault %s at %.3f s\n", qPrintable(name), t);
    });
    std::fprintf(stderr,
                 "cotilt-twin: layout %s; UR state %s:%u (%d Hz, %s layout), URScript %u, NatNet "
                 "%d.1 command port %u; partner %s\n",
                 s.layout.name.c_str(), qPrintable(s.address.toString()), server.urPort(),
                 s.urRateHz, s.urVersion == 3 ? "3.x 1060-byte" : "5.x 1116-byte",
                 server.scriptPort(), s.natnetMajor, server.natnetPort(), qPrintable(s.partner));

    QSocketNotifier input(STDIN_FILENO, QSocketNotifier::Read);
    QObject::connect(&input, &QSocketNotifier::activated, [&] {
        char buffer[256];
        const ssize_t n = ::read(STDIN_FILENO, buffer, sizeof buffer - 1);
        if (n <= 0) {
            input.setEnabled(false); // stdin closed: keep serving
            return;
        }
        buffer[n] = '\0';
        for (const QString& line : QString::fromLocal8Bit(buffer).split('\n', Qt::SkipEmptyParts)) {
            const QStringList w = line.simplified().split(' ');
            const QString cmd = w.value(0);
            if (cmd == "quit") {
                QCoreApplication::quit();
                return;
            }
            if (cmd == "clear") {
                server.clearFaults();
                continue;
            }
            QString spec = cmd == "occlude" ? QStringLiteral("occlusion") : cmd;
            if (w.size() > 1) {
                spec += QStringLiteral("@0+%1").arg(w[1]);
            }
            QString why;
            if (const auto f = twin::parseTwinFault(spec, &why)) {
                server.inject(*f);
            } else {
                std::fprintf(stderr, "cotilt-twin: %s\n", qPrintable(why));
            }
        }
    });
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    return app.exec();
}
