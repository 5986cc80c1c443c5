#pragma once
// Plane geometry in the field's local metric frame: x east, y north, metres, from the frame's
// origin (field/io projects maps there). Pure; polygons are plain data.
#include <cmath>
#include <string>
#include <vector>

namespace spray::field {

struct Vec2 {
  double x = 0.0, y = 0.0;
};
inline Vec2 operator+(Vec2 a, Vec2 b) noexcept { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) noexcept { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double k, Vec2 a) noexcept { return {k * a.x, k * a.y}; }
inline double dot(Vec2 a, Vec2 b) noexcept { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) noexcept { return a.x * b.y - a.y * b.x; }
inline double norm(Vec2 a) noexcept { return std::hypot(a.x, a.y); }

// Heading as GNSS gives it: radians clockwise from north. Unit vector along the track, and the
// unit vector to the right of it.
inline Vec2 heading_vector(double heading_rad) noexcept {
  return {std::sin(heading_rad), std::cos(heading_rad)};
}
inline Vec2 right_vector(double heading_rad) noexcept {
  return {std::cos(heading_rad), -std::sin(heading_rad)};
}

using Ring = std::vector<Vec2>;  // closed implicitly: the last point is not the first repeated
struct Polygon {
  Ring outer;
  std::vector<Ring> holes;
};

double ring_area_m2(const Ring& r) noexcept;  // absolute shoelace area
double polygon_area_m2(const Polygon& p) noexcept;  // outer minus holes
// Even-odd rule over the outer ring and the holes (a point in a hole is outside).
bool contains(const Polygon& p, Vec2 q) noexcept;

struct Box {
  double min_x = INFINITY, min_y = INFINITY, max_x = -INFINITY, max_y = -INFINITY;
  void add(Vec2 p) noexcept;
  bool empty() const noexcept { return min_x > max_x; }
};
Box bounds(const Polygon& p) noexcept;

// Where the local frame sits on the earth: the projected CRS (a UTM zone, "EPSG:326zz" north /
// "EPSG:327zz" south) and the projected coordinates of the local origin. local = projected − origin.
struct LocalFrame {
  std::string crs;
  double origin_e = 0.0, origin_n = 0.0;
};

}  // namespace spray::field
