#include "layout_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace cotilt::sim {

namespace geometry {

namespace {

bool separatedAlongEdgesOf(const Polygon& a, const Polygon& b) {
    for (std::size_t i = 0; i < a.size(); ++i) {
        const Vec2 e = sub(a[(i + 1) % a.size()], a[i]);
        const Vec2 n{-e.y, e.x};
        if (n.x == 0.0 && n.y == 0.0)
            continue;
        double minA = dot(n, a[0]), maxA = minA, minB = dot(n, b[0]), maxB = minB;
        for (const Vec2& p : a) {
            minA = std::min(minA, dot(n, p));
            maxA = std::max(maxA, dot(n, p));
        }
        for (const Vec2& p : b) {
            minB = std::min(minB, dot(n, p));
            maxB = std::max(maxB, dot(n, p));
        }
        if (maxA < minB || maxB < minA)
            return true;
    }
    return false;
}

} // namespace

double dot(Vec2 a, Vec2 b) {
    return a.x * b.x + a.y * b.y;
}
Vec2 sub(Vec2 a, Vec2 b) {
    return {a.x - b.x, a.y - b.y};
}
double length(Vec2 a) {
    return std::sqrt(dot(a, a));
}

double polygonDistance(const Polygon& a, const Polygon& b) {
    if (!separatedAlongEdgesOf(a, b) && !separatedAlongEdgesOf(b, a))
        return 0.0;
    double d = INFINITY;
    for (std::size_t i = 0; i < a.size(); ++i)
        for (const Vec2& p : b)
            d = std::min(d, distanceToSegment(p, a[i], a[(i + 1) % a.size()]));
    for (std::size_t i = 0; i < b.size(); ++i)
        for (const Vec2& p : a)
            d = std::min(d, distanceToSegment(p, b[i], b[(i + 1) % b.size()]));
    return d;
}

Polygon regionPolygon(const Region& r) {
    return corners(Obstacle{r.centre, r.halfExtents, 0.0});
}

} // namespace geometry

using namespace geometry;

double distanceToSegment(Vec2 p, Vec2 a, Vec2 b) {
    const Vec2 ab = sub(b, a);
    const double len2 = dot(ab, ab);
    double t = len2 > 0.0 ? dot(sub(p, a), ab) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return length(sub(p, {a.x + t * ab.x, a.y + t * ab.y}));
}

std::vector<Vec2> corners(const Obstacle& o) {
    const double c = std::cos(o.angleRad), s = std::sin(o.angleRad);
    const std::array<Vec2, 4> local{{{-o.halfExtents.x, -o.halfExtents.y},
                                     {o.halfExtents.x, -o.halfExtents.y},
                                     {o.halfExtents.x, o.halfExtents.y},
                                     {-o.halfExtents.x, o.halfExtents.y}}};
    std::vector<Vec2> out;
    out.reserve(4);
    for (const Vec2& l : local)
        out.push_back({o.centre.x + c * l.x - s * l.y, o.centre.y + s * l.x + c * l.y});
    return out;
}

double signedDistance(const Obstacle& o, Vec2 p) {
    // Into the rectangle's own frame, then the usual box distance.
    const double c = std::cos(o.angleRad), s = std::sin(o.angleRad);
    const Vec2 d = sub(p, o.centre);
    const double lx = std::abs(c * d.x + s * d.y) - o.halfExtents.x;
    const double ly = std::abs(-s * d.x + c * d.y) - o.halfExtents.y;
    const double outside = std::hypot(std::max(lx, 0.0), std::max(ly, 0.0));
    return outside + std::min(std::max(lx, ly), 0.0);
}

} // namespace cotilt::sim
