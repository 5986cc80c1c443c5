#include "spray/field/coverage_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::field {

namespace {
int floor_div(int a, int b) noexcept { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// Top-left rule on a counter-clockwise triangle: a centre exactly on an edge belongs to the
// triangle only for "owning" edges; the neighbour traverses the shared edge the other way round
// and so does not own it. Each cell is painted once per tiling.
bool owns(Vec2 a, Vec2 b) noexcept {
  const double dx = b.x - a.x, dy = b.y - a.y;
  return dy < 0.0 || (dy == 0.0 && dx > 0.0);
}
}  // namespace

CoverageMap::CoverageMap(double cell_m) : cell_m_(cell_m) {
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) throw std::invalid_argument("CoverageMap: cell_m must be > 0");
}

void CoverageMap::Tile::inc(int i, int j) noexcept {
  const int k = j * kTileCells + i;
  const int shift = (k & 3) * 2;
  const int c = (bits[k >> 2] >> shift) & 3;
  if (c < 3) bits[k >> 2] = static_cast<uint8_t>(bits[k >> 2] + (1 << shift));
}

CoverageMap::Tile& CoverageMap::tile(int tx, int ty) {
  auto& t = tiles_[key(tx, ty)];
  if (!t) t = std::make_unique<Tile>();
  return *t;
}

const CoverageMap::Tile* CoverageMap::find(int tx, int ty) const noexcept {
  const auto it = tiles_.find(key(tx, ty));
  return it == tiles_.end() ? nullptr : it->second.get();
}

void CoverageMap::paint_cell(int cx, int cy) {
  const int tx = floor_div(cx, kTileCells), ty = floor_div(cy, kTileCells);
  tile(tx, ty).inc(cx - tx * kTileCells, cy - ty * kTileCells);
}

std::size_t CoverageMap::paint_triangle(Vec2 a, Vec2 b, Vec2 c) {
  double area2 = cross(b - a, c - a);
  if (area2 == 0.0 || !std::isfinite(area2)) return 0;
  if (area2 < 0.0) std::swap(b, c);  // counter-clockwise
  const Vec2 v[3] = {a, b, c};
  const bool own[3] = {owns(v[0], v[1]), owns(v[1], v[2]), owns(v[2], v[0])};
  const double inv = 1.0 / cell_m_;
  const int x0 = static_cast<int>(std::floor(std::min({a.x, b.x, c.x}) * inv - 0.5));
  const int x1 = static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}) * inv - 0.5));
  const int y0 = static_cast<int>(std::floor(std::min({a.y, b.y, c.y}) * inv - 0.5));
  const int y1 = static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}) * inv - 0.5));
  std::size_t n = 0;
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      const Vec2 p{(cx + 0.5) * cell_m_, (cy + 0.5) * cell_m_};
      bool in = true;
      for (int e = 0; e < 3 && in; ++e) {
        const double w = cross(v[(e + 1) % 3] - v[e], p - v[e]);
        in = w > 0.0 || (w == 0.0 && own[e]);
      }
      if (in) {
        paint_cell(cx, cy);
        ++n;
      }
    }
  }
  return n;
}

std::size_t CoverageMap::paint_quad(Vec2 l0, Vec2 r0, Vec2 l1, Vec2 r1) {
  // Split along l0–r1; each triangle keeps its own orientation so a quad that folds over itself
  // (a tight turn) paints its overlap twice, as a real boom would spray it.
  return paint_triangle(l0, r0, r1) + paint_triangle(l0, r1, l1);
}

int CoverageMap::count_at(Vec2 p) const noexcept {
  const int cx = static_cast<int>(std::floor(p.x / cell_m_)), cy = static_cast<int>(std::floor(p.y / cell_m_));
  const int tx = floor_div(cx, kTileCells), ty = floor_div(cy, kTileCells);
  const Tile* t = find(tx, ty);
  return t ? t->get(cx - tx * kTileCells, cy - ty * kTileCells) : 0;
}

double CoverageMap::covered_fraction(Vec2 a, Vec2 b) const noexcept {
  const double len = norm(b - a);
  const int n = std::max(1, static_cast<int>(std::ceil(len / cell_m_)));
  int covered = 0;
  for (int k = 0; k < n; ++k) {
    const double s = (k + 0.5) / n;
    if (count_at(a + s * (b - a)) > 0) ++covered;
  }
  return static_cast<double>(covered) / n;
}

std::size_t CoverageMap::memory_bytes() const noexcept {
  // Tiles plus the hash map's nodes and buckets (approximate: libstdc++ node = key + pointer + next).
  return tiles_.size() * (sizeof(Tile) + sizeof(uint64_t) + 2 * sizeof(void*)) +
         tiles_.bucket_count() * sizeof(void*);
}

}  // namespace spray::field
