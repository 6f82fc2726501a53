// Issue 2, point 6: every invalid layout gives an error naming the file and
// the field, and nothing is simulated. Plus: the shipped layouts load, and a
// layout survives a round trip through its JSON form.

#include "cotilt/sim/tray_world.h"
#include "sim_test_support.h"

#include <QtTest>

#include <nlohmann/json.hpp>

#include <fstream>
#include <functional>

using namespace cotilt::sim;
using cotilt::sim::testing::shipped;
using nlohmann::json;

namespace {

json paperJson() {
    std::ifstream in(std::string(COTILT_RESOURCES_DIR) + "/layouts/paper.json");
    return json::parse(in);
}

// Parses the text under the name "bad.json" and returns the error it gave.
LayoutError errorFor(const std::string& text, const std::string& file = "bad.json") {
    try {
        parseLayout(text, file);
    } catch (const LayoutError& e) {
        return e;
    }
    QTest::qFail("the layout was accepted", __FILE__, __LINE__);
    return LayoutError(file, "", "accepted");
}

LayoutError errorFor(const std::function<void(json&)>& edit) {
    json j = paperJson();
    edit(j);
    return errorFor(j.dump(2));
}

} // namespace

// The error must name the file and the field, in its message too.
#define CHECK_NAMES(error, fileName, fieldName)                                                    \
    do {                                                                                           \
        const LayoutError& e_ = (error);                                                           \
        qInfo("%s", e_.what());                                                                    \
        QCOMPARE(QString::fromStdString(e_.file()), QString(fileName));                            \
        QCOMPARE(QString::fromStdString(e_.field()), QString(fieldName));                          \
        QVERIFY(QString(e_.what()).startsWith(QString(fileName) + ": " + QString(fieldName)));     \
    } while (0)

class TestSimLayoutErrors : public QObject {
    Q_OBJECT

private slots:
    void shippedLayoutsLoadAndRoundTrip() {
        const auto names = shippedLayoutNames(COTILT_RESOURCES_DIR);
        QVERIFY(std::find(names.begin(), names.end(), "paper") != names.end());
        QVERIFY(std::find(names.begin(), names.end(), "open") != names.end());
        QVERIFY(names.size() >= 3);
        for (const auto& name : names) {
            const Layout l = loadShippedLayout(name, COTILT_RESOURCES_DIR);
            QCOMPARE(QString::fromStdString(l.name), QString::fromStdString(name));
            const Layout back = parseLayout(layoutToJson(l), name + ".json");
            QCOMPARE(layoutToJson(back), layoutToJson(l));
            QCOMPARE(back.goal.radius, l.goal.radius);
            QCOMPARE(back.obstacles.size(), l.obstacles.size());
        }
        QVERIFY(shipped("open").obstacles.empty());
        QVERIFY(!shipped("paper").obstacles.empty());
        // paper: start and goal differ in both x and y.
        const Layout p = shipped("paper");
        QVERIFY(std::abs(p.start.centre.x - p.goal.centre.x) > 0.1);
        QVERIFY(std::abs(p.start.centre.y - p.goal.centre.y) > 0.1);
    }

    void malformedJson() {
        QTemporaryDir dir;
        const QString path = dir.filePath("broken.json");
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("{\n  \"name\": \"broken\",\n  \"tray\": { \"size_m\": [0.4, 0.4] \n");
        f.close();
        try {
            loadLayout(path.toStdString());
            QFAIL("a truncated file was accepted");
        } catch (const LayoutError& e) {
            qInfo("%s", e.what());
            QCOMPARE(QString::fromStdString(e.file()), path);
            QVERIFY(QString(e.what()).startsWith(path + ": not valid JSON"));
            QVERIFY(QString(e.what()).contains("line 4")); // where the parser gave up
        }
        CHECK_NAMES(errorFor("[1, 2]"), "bad.json", "");
    }

    void missingFile() {
        try {
            loadLayout("/nonexistent/tray.json");
            QFAIL("a missing file was accepted");
        } catch (const LayoutError& e) {
            QVERIFY(QString(e.what()).startsWith("/nonexistent/tray.json: cannot be opened"));
        }
        try {
            loadShippedLayout("papr", COTILT_RESOURCES_DIR);
            QFAIL("an unknown layout name was accepted");
        } catch (const LayoutError& e) {
            qInfo("%s", e.what());
            QVERIFY(QString(e.what()).contains("no shipped layout named 'papr'"));
            QVERIFY(QString(e.what()).contains("paper"));
        }
    }

    void missingField() {
        CHECK_NAMES(errorFor([](json& j) { j["goal"].erase("radius_m"); }), "bad.json",
                    "goal.radius_m");
        CHECK_NAMES(errorFor([](json& j) { j.erase("start"); }), "bad.json", "start");
        CHECK_NAMES(errorFor([](json& j) { j["obstacles"][0].erase("half_extents_m"); }),
                    "bad.json", "obstacles[0].half_extents_m");
        QVERIFY(QString(errorFor([](json& j) { j["goal"].erase("radius_m"); }).what())
                    .contains("missing"));
    }

    void wrongTypeOrUnknownField() {
        CHECK_NAMES(errorFor([](json& j) { j["goal"]["radius_m"] = "2 cm"; }), "bad.json",
                    "goal.radius_m");
        CHECK_NAMES(errorFor([](json& j) { j["goal"]["centre_m"] = json::array({0.1}); }),
                    "bad.json", "goal.centre_m");
        CHECK_NAMES(errorFor([](json& j) { j["ball"]["radius"] = 0.02; }), "bad.json",
                    "ball.radius");
    }

    void goalOutsideTray() {
        const LayoutError e = errorFor([](json& j) { j["goal"]["centre_m"] = {0.3, -0.1}; });
        CHECK_NAMES(e, "bad.json", "goal.centre_m");
        QVERIFY(QString(e.what()).contains("outside the tray"));
        // Inside the walls but where the ball's centre cannot go is outside too.
        CHECK_NAMES(errorFor([](json& j) {
                        j["goal"]["centre_m"] = {0.19, -0.1};
                    }),
                    "bad.json", "goal.centre_m");
    }

    void startRegionInsideObstacle() {
        const LayoutError e = errorFor([](json& j) {
            j["start"]["centre_m"] = {0.0, 0.1}; // on the bar from the top wall
            j["start"]["half_extents_m"] = {0.01, 0.01};
        });
        CHECK_NAMES(e, "bad.json", "start");
        QVERIFY(QString(e.what()).contains("obstacles[0]"));
        // Overlapping it by less than the ball's radius counts as well.
        CHECK_NAMES(errorFor([](json& j) {
                        j["start"]["centre_m"] = {-0.045, 0.1};
                    }),
                    "bad.json", "start");
    }

    void nonPositiveSize() {
        CHECK_NAMES(errorFor([](json& j) {
                        j["tray"]["size_m"] = {0.0, 0.4};
                    }),
                    "bad.json", "tray.size_m[0]");
        const LayoutError e = errorFor([](json& j) { j["goal"]["radius_m"] = -0.01; });
        CHECK_NAMES(e, "bad.json", "goal.radius_m");
        QCOMPARE(QString(e.what()),
                 QString("bad.json: goal.radius_m: must be > 0 and ≤ 10 m (got -0.01)"));
        CHECK_NAMES(errorFor([](json& j) { j["ball"]["radius_m"] = 0; }), "bad.json",
                    "ball.radius_m");
        CHECK_NAMES(errorFor([](json& j) {
                        j["obstacles"][0]["half_extents_m"] = {0.01, -0.1};
                    }),
                    "bad.json", "obstacles[0].half_extents_m[1]");
    }

    void pathThroughObstacle() {
        CHECK_NAMES(errorFor([](json& j) {
                        j["path"]["waypoints_m"] = {{-0.1, 0.1}, {0.1, 0.1}, {0.1, -0.1}};
                    }),
                    "bad.json", "path.waypoints_m[0]");
        CHECK_NAMES(errorFor([](json& j) {
                        j["path"]["waypoints_m"] = {{-0.09, -0.11}};
                    }),
                    "bad.json", "path.waypoints_m[0]");
    }

    void nothingIsSimulatedFromAnInvalidLayout() {
        Layout l = shipped("paper");
        l.goal.radius = 0.0;
        QVERIFY_THROWS_EXCEPTION(LayoutError, TrayWorld(l, 1));
        l = shipped("paper");
        l.substepHz = 100; // below the 240 Hz the dynamics need
        try {
            TrayWorld w(l, 1);
            QFAIL("a 100 Hz world was built");
        } catch (const LayoutError& e) {
            QCOMPARE(QString::fromStdString(e.field()), QString("timing.substep_hz"));
        }
    }
};

QTEST_GUILESS_MAIN(TestSimLayoutErrors)
#include "test_sim_layout_errors.moc"
