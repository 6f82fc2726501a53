#include "cotilt/sim/layout.h"

#include "layout_geometry.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

namespace cotilt::sim {

using namespace geometry;

namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

std::string point(Vec2 p) {
    return "(" + num(p.x) + ", " + num(p.y) + ")";
}

std::string typeName(const json& j) {
    if (j.is_null())
        return "null";
    if (j.is_boolean())
        return "a boolean";
    if (j.is_number())
        return "a number";
    if (j.is_string())
        return "a string";
    if (j.is_array())
        return "an array";
    return "an object";
}

// Reads fields out of one JSON object, naming each by its dotted path in errors.
class Reader {
public:
    Reader(const std::string& file, const json& object, std::string path)
        : m_file(file)
        , m_object(object)
        , m_path(std::move(path)) {}

    std::string field(const std::string& key) const {
        return m_path.empty() ? key : m_path + "." + key;
    }

    [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
        throw LayoutError(m_file, field(key), problem);
    }

    // Rejects keys not in the list, so a typo is not silently ignored.
    void allowOnly(std::initializer_list<const char*> keys) const {
        for (auto it = m_object.begin(); it != m_object.end(); ++it) {
            bool known = false;
            for (const char* k : keys)
                known = known || it.key() == k;
            if (!known) {
                std::string list;
                for (const char* k : keys)
                    list += (list.empty() ? "" : ", ") + std::string(k);
                fail(it.key(), "unknown field (known here: " + list + ")");
            }
        }
    }

    bool has(const std::string& key) const { return m_object.contains(key); }

    const json& require(const std::string& key, const std::string& what) const {
        if (!m_object.contains(key))
            fail(key, "missing (required: " + what + ")");
        return m_object.at(key);
    }

    Reader object(const std::string& key, const std::string& what) const {
        const json& j = require(key, what);
        if (!j.is_object())
            fail(key, "must be an object (got " + typeName(j) + ")");
        return Reader(m_file, j, field(key));
    }

    double number(const std::string& key, const std::string& what) const {
        return toNumber(require(key, what), field(key));
    }

    double number(const std::string& key, double fallback) const {
        return has(key) ? toNumber(m_object.at(key), field(key)) : fallback;
    }

    Vec2 vec2(const std::string& key, const std::string& what) const {
        return toVec2(require(key, what), field(key));
    }

    Vec2 vec2(const std::string& key, Vec2 fallback) const {
        return has(key) ? toVec2(m_object.at(key), field(key)) : fallback;
    }

    std::string string(const std::string& key, const std::string& fallback) const {
        if (!has(key))
            return fallback;
        const json& j = m_object.at(key);
        if (!j.is_string())
            fail(key, "must be a string (got " + typeName(j) + ")");
        return j.get<std::string>();
    }

    const json& array(const std::string& key, const std::string& what) const {
        const json& j = require(key, what);
        if (!j.is_array())
            fail(key, "must be an array (got " + typeName(j) + ")");
        return j;
    }

    double toNumber(const json& j, const std::string& fieldName) const {
        if (!j.is_number())
            throw LayoutError(m_file, fieldName, "must be a number (got " + typeName(j) + ")");
        const double v = j.get<double>();
        if (!std::isfinite(v))
            throw LayoutError(m_file, fieldName, "must be finite");
        return v;
    }

    Vec2 toVec2(const json& j, const std::string& fieldName) const {
        if (!j.is_array() || j.size() != 2)
            throw LayoutError(m_file, fieldName,
                              "must be [x, y], two numbers (got " +
                                  (j.is_array() ? std::to_string(j.size()) +
                                                      (j.size() == 1 ? " value" : " values")
                                                : typeName(j)) +
                                  ")");
        return {toNumber(j[0], fieldName + "[0]"), toNumber(j[1], fieldName + "[1]")};
    }

    const std::string& file() const { return m_file; }

private:
    const std::string& m_file;
    const json& m_object;
    std::string m_path;
};

// The physical ranges of a layout's quantities (docs/formats.md): far beyond
// any tray a lab builds, but finite, so that Box2D and the partners never see
// a value that turns states into NaN.
constexpr double kMaxTraySizeM = 10.0;
constexpr double kMaxWallThicknessM = 1.0;
constexpr double kMaxBallRadiusM = 1.0;
constexpr double kMaxBallMassKg = 100.0;
constexpr double kMaxTiltRateRadPerS = 100.0;
constexpr double kMaxPeriodS = 10.0;
constexpr double kMaxGravityMPerS2 = 100.0;

void requireRange(const std::string& file, const std::string& field, double v, double lo,
                  double hi) {
    if (!(v >= lo && v <= hi))
        throw LayoutError(file, field,
                          "must be in [" + num(lo) + ", " + num(hi) + "] (got " + num(v) + ")");
}

// > 0 and at most `hi`: a physical quantity a tray can have (docs/formats.md lists each range).
void requirePositiveAtMost(const std::string& file, const std::string& field, double v, double hi,
                           const char* unit) {
    if (!(v > 0.0 && v <= hi))
        throw LayoutError(file, field,
                          "must be > 0 and ≤ " + num(hi) + " " + unit + " (got " + num(v) + ")");
}

void requireFinitePoint(const std::string& file, const std::string& field, Vec2 p) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
        throw LayoutError(file, field, "must be finite (got " + point(p) + ")");
}

std::string stemOf(const std::string& path) {
    return std::filesystem::path(path).stem().string();
}

} // namespace

int Layout::substepsPerPeriod() const {
    return static_cast<int>(std::lround(periodS * substepHz));
}

LayoutError::LayoutError(std::string file, std::string field, const std::string& problem)
    : std::runtime_error(file + ": " + (field.empty() ? std::string() : field + ": ") + problem)
    , m_file(std::move(file))
    , m_field(std::move(field))
    , m_problem(problem) {}

// The tilt actuation, the sensor and the timing (docs/formats.md gives the ranges).
void validateActuationAndTiming(const Layout& L, const std::string& file) {
    requireRange(file, "actuation.tilt_limit_rad", L.tiltLimitRad, 1e-6, 0.5);
    requirePositiveAtMost(file, "actuation.max_tilt_rate_rad_per_s", L.maxTiltRateRadPerS,
                          kMaxTiltRateRadPerS, "rad/s");
    requireRange(file, "actuation.lag_s", L.actuationLagS, 0.0, 10.0);
    for (std::size_t k = 0; k < L.startTiltsRad.size(); ++k) {
        const Vec2 t = L.startTiltsRad[k];
        if (!(std::abs(t.x) <= L.tiltLimitRad && std::abs(t.y) <= L.tiltLimitRad))
            throw LayoutError(file, "actuation.start_tilts_rad[" + std::to_string(k) + "]",
                              "beyond the tilt limit ±" + num(L.tiltLimitRad) + " rad (got " +
                                  point(t) + ")");
    }
    requireRange(file, "sensor.position_noise_std_m", L.positionNoiseStdM, 0.0, 0.1);
    requirePositiveAtMost(file, "timing.period_s", L.periodS, kMaxPeriodS, "s");
    if (!(L.substepHz >= 240.0 && L.substepHz <= 100000.0))
        throw LayoutError(file, "timing.substep_hz",
                          "must be in [240, 100000] (got " + num(L.substepHz) + ")");
    const double n = L.periodS * L.substepHz;
    if (std::abs(n - std::round(n)) > 1e-6 * n)
        throw LayoutError(file, "timing.substep_hz",
                          "period_s × substep_hz must be a whole number of sub-steps (got " +
                              num(n) + ")");
    requirePositiveAtMost(file, "timing.gravity_m_per_s2", L.gravityMPerS2, kMaxGravityMPerS2,
                          "m/s²");
}

void validateLayout(const Layout& L, const std::string& file) {
    requirePositiveAtMost(file, "tray.size_m[0]", L.traySize.x, kMaxTraySizeM, "m");
    requirePositiveAtMost(file, "tray.size_m[1]", L.traySize.y, kMaxTraySizeM, "m");
    requirePositiveAtMost(file, "tray.wall_thickness_m", L.wallThicknessM, kMaxWallThicknessM, "m");
    requireRange(file, "tray.restitution", L.wallRestitution, 0.0, 1.0);
    requirePositiveAtMost(file, "ball.radius_m", L.ballRadiusM, kMaxBallRadiusM, "m");
    requirePositiveAtMost(file, "ball.mass_kg", L.ballMassKg, kMaxBallMassKg, "kg");
    requireRange(file, "ball.rolling_resistance", L.rollingResistance, 0.0, 0.5);
    const double r = L.ballRadiusM;
    if (2.0 * r >= std::min(L.traySize.x, L.traySize.y))
        throw LayoutError(file, "ball.radius_m",
                          "the ball (" + num(2 * r) + " m across) does not fit in the tray (" +
                              num(L.traySize.x) + " m × " + num(L.traySize.y) + " m)");
    // The ball centre stays within ±reach of the tray centre.
    const Vec2 reach{L.traySize.x / 2 - r, L.traySize.y / 2 - r};
    const auto reachable = [&](Vec2 p) {
        return std::abs(p.x) <= reach.x && std::abs(p.y) <= reach.y;
    };
    const std::string reachText =
        "the ball centre stays within ±" + num(reach.x) + " m × ±" + num(reach.y) + " m";

    for (std::size_t i = 0; i < L.obstacles.size(); ++i) {
        const Obstacle& o = L.obstacles[i];
        const std::string f = "obstacles[" + std::to_string(i) + "]";
        requirePositiveAtMost(file, f + ".half_extents_m[0]", o.halfExtents.x, kMaxTraySizeM, "m");
        requirePositiveAtMost(file, f + ".half_extents_m[1]", o.halfExtents.y, kMaxTraySizeM, "m");
        requireFinitePoint(file, f + ".centre_m", o.centre);
        if (std::abs(o.centre.x) > L.traySize.x / 2 || std::abs(o.centre.y) > L.traySize.y / 2)
            throw LayoutError(file, f + ".centre_m",
                              "outside the tray (got " + point(o.centre) + ")");
        if (!std::isfinite(o.angleRad))
            throw LayoutError(file, f + ".angle_rad", "must be finite");
    }

    // Start region: inside the tray with room for the ball, clear of obstacles and the goal.
    if (L.start.halfExtents.x < 0 || L.start.halfExtents.y < 0)
        throw LayoutError(file, "start.half_extents_m",
                          "must be >= 0 (got " + point(L.start.halfExtents) + ")");
    requirePositiveAtMost(file, "goal.radius_m", L.goal.radius, kMaxTraySizeM, "m");
    requireFinitePoint(file, "start.centre_m", L.start.centre);
    requireFinitePoint(file, "goal.centre_m", L.goal.centre);
    for (const Vec2& p : regionPolygon(L.start))
        if (!reachable(p))
            throw LayoutError(file, "start",
                              "reaches outside the tray (corner " + point(p) + "; " + reachText +
                                  ")");
    for (std::size_t i = 0; i < L.obstacles.size(); ++i) {
        const double gap = polygonDistance(regionPolygon(L.start), corners(L.obstacles[i]));
        if (gap < r)
            throw LayoutError(file, "start",
                              (gap == 0.0 ? "lies in obstacles[" : "too close to obstacles[") +
                                  std::to_string(i) + "]: the ball (radius " + num(r) +
                                  " m) would overlap it (clearance " + num(gap) + " m)");
    }

    // Goal: the ball centre must be able to get there.
    if (!reachable(L.goal.centre))
        throw LayoutError(file, "goal.centre_m",
                          "outside the tray (got " + point(L.goal.centre) + "; " + reachText + ")");
    for (std::size_t i = 0; i < L.obstacles.size(); ++i)
        if (signedDistance(L.obstacles[i], L.goal.centre) < r)
            throw LayoutError(file, "goal.centre_m",
                              "in or within a ball radius of obstacles[" + std::to_string(i) +
                                  "]: the ball centre cannot get there");
    if (polygonDistance(regionPolygon(L.start), {L.goal.centre}) <= L.goal.radius)
        throw LayoutError(file, "start", "overlaps the goal: every episode would start reached");

    // Path: reachable waypoints ending in the goal, legs clear of obstacles.
    if (L.path.empty())
        throw LayoutError(file, "path.waypoints_m", "must hold at least one waypoint (the goal)");
    requirePositiveAtMost(file, "path.capture_radius_m", L.pathCaptureRadiusM, kMaxTraySizeM, "m");
    for (std::size_t k = 0; k < L.path.size(); ++k) {
        const std::string f = "path.waypoints_m[" + std::to_string(k) + "]";
        if (!reachable(L.path[k]))
            throw LayoutError(file, f,
                              "outside the tray (got " + point(L.path[k]) + "; " + reachText + ")");
        for (std::size_t i = 0; i < L.obstacles.size(); ++i) {
            const Polygon leg =
                k + 1 < L.path.size() ? Polygon{L.path[k], L.path[k + 1]} : Polygon{L.path[k]};
            const double gap = polygonDistance(leg, corners(L.obstacles[i]));
            if (gap < r)
                throw LayoutError(file, f,
                                  (k + 1 < L.path.size() ? "the leg to the next waypoint passes "
                                                         : std::string("lies ")) +
                                      "within " + num(gap) + " m of obstacles[" +
                                      std::to_string(i) + "] (less than the ball radius " + num(r) +
                                      " m)");
        }
    }
    {
        const Vec2 last = L.path.back();
        if (length(sub(last, L.goal.centre)) > L.goal.radius)
            throw LayoutError(file, "path.waypoints_m[" + std::to_string(L.path.size() - 1) + "]",
                              "the last waypoint must lie in the goal (got " + point(last) +
                                  ", goal " + point(L.goal.centre) + " radius " +
                                  num(L.goal.radius) + " m)");
    }

    validateActuationAndTiming(L, file);
}

// The layout's JSON; nlohmann::json keeps the last of duplicate keys silently,
// so they are refused here, naming the key.
json parseRefusingDuplicates(const std::string& text, const std::string& file) {
    json doc;
    std::vector<std::set<std::string>> keys;
    std::vector<std::string> keyPath;
    std::string duplicate;
    const json::parser_callback_t refuseDuplicates = [&](int depth, json::parse_event_t event,
                                                         json& parsed) {
        if (event == json::parse_event_t::object_start) {
            keys.emplace_back();
        } else if (event == json::parse_event_t::object_end) {
            if (!keys.empty())
                keys.pop_back();
        } else if (event == json::parse_event_t::key && !keys.empty()) {
            const std::string key = parsed.get<std::string>();
            keyPath.resize(static_cast<std::size_t>(std::max(depth, 1)));
            keyPath.back() = key;
            if (!keys.back().insert(key).second && duplicate.empty()) {
                for (const std::string& k : keyPath)
                    duplicate += (duplicate.empty() ? "" : ".") + k;
            }
        }
        return true;
    };
    try {
        doc = json::parse(text, refuseDuplicates);
    } catch (const json::parse_error& e) {
        // e.what() is "[json.exception.parse_error.101] parse error at line 3, column 5: ...".
        std::string what = e.what();
        const auto at = what.find("parse error");
        throw LayoutError(file, "",
                          "not valid JSON: " + (at == std::string::npos ? what : what.substr(at)));
    } catch (const json::exception& e) {
        // A number beyond a double ("1e999": out_of_range.406) and the like.
        std::string what = e.what();
        const auto at = what.find("] ");
        throw LayoutError(file, "",
                          "not a layout JSON can hold: " +
                              (at == std::string::npos ? what : what.substr(at + 2)) +
                              " (every number must be a finite double)");
    }
    if (!doc.is_object())
        throw LayoutError(file, "", "must be a JSON object (got " + typeName(doc) + ")");
    if (!duplicate.empty())
        throw LayoutError(file, duplicate,
                          "the key appears twice in its object: remove one, so that no value is "
                          "silently dropped");

    return doc;
}

Layout parseLayout(const std::string& text, const std::string& file) {
    const json doc = parseRefusingDuplicates(text, file);

    Layout L;
    const Reader top(file, doc, "");
    top.allowOnly({"name", "description", "tray", "ball", "obstacles", "start", "goal", "path",
                   "actuation", "sensor", "timing"});
    L.name = top.string("name", stemOf(file));
    L.description = top.string("description", "");

    const Reader tray = top.object("tray", "the tray's play area and walls");
    tray.allowOnly({"size_m", "wall_thickness_m", "restitution"});
    L.traySize = tray.vec2("size_m", "the inner width and height of the tray, m");
    L.wallThicknessM = tray.number("wall_thickness_m", L.wallThicknessM);
    L.wallRestitution = tray.number("restitution", L.wallRestitution);

    const Reader ball = top.object("ball", "the ball's size and mass");
    ball.allowOnly({"radius_m", "mass_kg", "rolling_resistance"});
    L.ballRadiusM = ball.number("radius_m", "the ball radius, m");
    L.ballMassKg = ball.number("mass_kg", L.ballMassKg);
    L.rollingResistance = ball.number("rolling_resistance", L.rollingResistance);

    if (top.has("obstacles")) {
        const json& list = top.array("obstacles", "");
        for (std::size_t i = 0; i < list.size(); ++i) {
            const std::string f = "obstacles[" + std::to_string(i) + "]";
            if (!list[i].is_object())
                throw LayoutError(file, f, "must be an object (got " + typeName(list[i]) + ")");
            const Reader o(file, list[i], f);
            o.allowOnly({"centre_m", "half_extents_m", "angle_rad", "angle_deg"});
            Obstacle ob;
            ob.centre = o.vec2("centre_m", "the rectangle's centre, m");
            ob.halfExtents = o.vec2("half_extents_m", "half the rectangle's width and height, m");
            if (o.has("angle_rad") && o.has("angle_deg"))
                o.fail("angle_deg", "give angle_rad or angle_deg, not both");
            ob.angleRad = o.has("angle_deg") ? o.number("angle_deg", 0.0) * kPi / 180.0
                                             : o.number("angle_rad", 0.0);
            L.obstacles.push_back(ob);
        }
    }

    const Reader start = top.object("start", "the region the ball is reset into");
    start.allowOnly({"centre_m", "half_extents_m"});
    L.start.centre = start.vec2("centre_m", "the start region's centre, m");
    L.start.halfExtents =
        start.vec2("half_extents_m", "half the start region's width and height, m");

    const Reader goal = top.object("goal", "the goal disc");
    goal.allowOnly({"centre_m", "radius_m"});
    L.goal.centre = goal.vec2("centre_m", "the goal's centre, m");
    L.goal.radius = goal.number("radius_m", "the goal's radius, m");

    const Reader path = top.object("path", "the waypoints from the start to the goal");
    path.allowOnly({"waypoints_m", "capture_radius_m"});
    const json& wps = path.array("waypoints_m", "[[x, y], ...] from the start to the goal, m");
    for (std::size_t k = 0; k < wps.size(); ++k)
        L.path.push_back(path.toVec2(wps[k], "path.waypoints_m[" + std::to_string(k) + "]"));
    L.pathCaptureRadiusM = path.number("capture_radius_m", L.pathCaptureRadiusM);

    if (top.has("actuation")) {
        const Reader a = top.object("actuation", "");
        a.allowOnly({"tilt_limit_rad", "max_tilt_rate_rad_per_s", "lag_s", "start_tilts_rad"});
        L.tiltLimitRad = a.number("tilt_limit_rad", L.tiltLimitRad);
        L.maxTiltRateRadPerS = a.number("max_tilt_rate_rad_per_s", L.maxTiltRateRadPerS);
        L.actuationLagS = a.number("lag_s", L.actuationLagS);
        if (a.has("start_tilts_rad")) {
            const json& tilts = a.array("start_tilts_rad", "");
            for (std::size_t k = 0; k < tilts.size(); ++k)
                L.startTiltsRad.push_back(
                    a.toVec2(tilts[k], "actuation.start_tilts_rad[" + std::to_string(k) + "]"));
        }
    }
    if (top.has("sensor")) {
        const Reader s = top.object("sensor", "");
        s.allowOnly({"position_noise_std_m"});
        L.positionNoiseStdM = s.number("position_noise_std_m", L.positionNoiseStdM);
    }
    if (top.has("timing")) {
        const Reader t = top.object("timing", "");
        t.allowOnly({"period_s", "substep_hz", "gravity_m_per_s2"});
        L.periodS = t.number("period_s", L.periodS);
        L.substepHz = t.number("substep_hz", L.substepHz);
        L.gravityMPerS2 = t.number("gravity_m_per_s2", L.gravityMPerS2);
    }

    validateLayout(L, file);
    return L;
}

Layout loadLayout(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw LayoutError(path, "", "cannot be opened (does the file exist and is it readable?)");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad())
        throw LayoutError(path, "", "could not be read");
    return parseLayout(text.str(), path);
}

std::vector<std::string> shippedLayoutNames(const std::string& resourcesDir) {
    std::vector<std::string> names;
    std::error_code ec;
    const std::filesystem::path dir = std::filesystem::path(resourcesDir) / "layouts";
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
        if (entry.is_regular_file() && entry.path().extension() == ".json")
            names.push_back(entry.path().stem().string());
    std::sort(names.begin(), names.end());
    return names;
}

Layout loadShippedLayout(const std::string& name, const std::string& resourcesDir) {
    const std::string path =
        (std::filesystem::path(resourcesDir) / "layouts" / (name + ".json")).string();
    if (!std::filesystem::exists(path)) {
        std::string list;
        for (const auto& n : shippedLayoutNames(resourcesDir))
            list += (list.empty() ? "" : ", ") + n;
        throw LayoutError(path, "",
                          "no shipped layout named '" + name +
                              "' (shipped: " + (list.empty() ? "none found" : list) + ")");
    }
    return loadLayout(path);
}

Layout resolveLayout(const std::string& nameOrFile, const std::string& resourcesDir) {
    const bool isFile = nameOrFile.find('/') != std::string::npos ||
                        (nameOrFile.size() > 5 && nameOrFile.ends_with(".json"));
    return isFile ? loadLayout(nameOrFile) : loadShippedLayout(nameOrFile, resourcesDir);
}

std::string layoutToJson(const Layout& L) {
    using ojson = nlohmann::ordered_json;
    const auto v = [](Vec2 p) { return ojson::array({p.x, p.y}); };
    ojson doc;
    doc["name"] = L.name;
    if (!L.description.empty())
        doc["description"] = L.description;
    doc["tray"] = {{"size_m", v(L.traySize)},
                   {"wall_thickness_m", L.wallThicknessM},
                   {"restitution", L.wallRestitution}};
    doc["ball"] = {{"radius_m", L.ballRadiusM},
                   {"mass_kg", L.ballMassKg},
                   {"rolling_resistance", L.rollingResistance}};
    ojson obstacles = ojson::array();
    for (const Obstacle& o : L.obstacles)
        obstacles.push_back(ojson{{"centre_m", v(o.centre)},
                                  {"half_extents_m", v(o.halfExtents)},
                                  {"angle_rad", o.angleRad}});
    doc["obstacles"] = obstacles;
    doc["start"] = {{"centre_m", v(L.start.centre)}, {"half_extents_m", v(L.start.halfExtents)}};
    doc["goal"] = {{"centre_m", v(L.goal.centre)}, {"radius_m", L.goal.radius}};
    ojson wps = ojson::array();
    for (const Vec2& p : L.path)
        wps.push_back(v(p));
    doc["path"] = {{"waypoints_m", wps}, {"capture_radius_m", L.pathCaptureRadiusM}};
    ojson tilts = ojson::array();
    for (const Vec2& t : L.startTiltsRad)
        tilts.push_back(v(t));
    doc["actuation"] = {{"tilt_limit_rad", L.tiltLimitRad},
                        {"max_tilt_rate_rad_per_s", L.maxTiltRateRadPerS},
                        {"lag_s", L.actuationLagS},
                        {"start_tilts_rad", tilts}};
    doc["sensor"] = {{"position_noise_std_m", L.positionNoiseStdM}};
    doc["timing"] = {{"period_s", L.periodS},
                     {"substep_hz", L.substepHz},
                     {"gravity_m_per_s2", L.gravityMPerS2}};
    return doc.dump(2) + "\n";
}

} // namespace cotilt::sim
