#pragma once
// The plane geometry of layout validation (sim/src only): convex polygons in
// double precision. The public part (distanceToSegment, corners,
// signedDistance) is declared in cotilt/sim/layout.h.

#include "cotilt/sim/layout.h"

#include <vector>

namespace cotilt::sim::geometry {

using Polygon = std::vector<Vec2>;

double dot(Vec2 a, Vec2 b);
Vec2 sub(Vec2 a, Vec2 b);
double length(Vec2 a);
// The distance between two convex polygons (a segment or a point counts as
// one); 0 if they overlap.
double polygonDistance(const Polygon& a, const Polygon& b);
// A region's four corners.
Polygon regionPolygon(const Region& r);

} // namespace cotilt::sim::geometry
