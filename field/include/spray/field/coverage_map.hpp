#pragma once
// Coverage map: how many times each ~10 cm cell was sprayed (0…3, saturating), in sparse tiles of
// 64 × 64 cells allocated on first paint, so the cost of a paint or a query depends on the area
// touched, not on the field's size; 2 bits per cell = 25 MB for 100 ha fully covered.
// A cell is painted when its centre is inside a painted triangle, with a top-left fill rule, so
// quads that share an edge (consecutive boom positions, adjacent sections) paint it once.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>

#include "spray/field/geometry.hpp"

namespace spray::field {

class CoverageMap {
 public:
  static constexpr int kTileCells = 64;
  explicit CoverageMap(double cell_m = 0.1);

  // The quad a section swept from edges (l0, r0) to (l1, r1): every cell centre inside +1.
  // Returns the number of cells painted.
  std::size_t paint_quad(Vec2 l0, Vec2 r0, Vec2 l1, Vec2 r1);
  std::size_t paint_triangle(Vec2 a, Vec2 b, Vec2 c);
  // Times the cell containing p was sprayed (0 where never).
  int count_at(Vec2 p) const noexcept;
  // Fraction of the segment a→b (a section's nozzle line) over cells sprayed at least once,
  // sampled every cell. 0 for a zero-length segment over uncovered ground.
  double covered_fraction(Vec2 a, Vec2 b) const noexcept;

  double cell_m() const noexcept { return cell_m_; }
  std::size_t tiles() const noexcept { return tiles_.size(); }
  std::size_t memory_bytes() const noexcept;
  // Calls f(cell_centre, count) for every cell with count > 0 (tile order).
  template <class F>
  void for_each_painted(F&& f) const {
    for (const auto& [key, tile] : tiles_) {
      const int tx = static_cast<int32_t>(key >> 32), ty = static_cast<int32_t>(key & 0xffffffffu);
      for (int j = 0; j < kTileCells; ++j)
        for (int i = 0; i < kTileCells; ++i) {
          const int c = tile->get(i, j);
          if (c > 0)
            f(Vec2{(tx * kTileCells + i + 0.5) * cell_m_, (ty * kTileCells + j + 0.5) * cell_m_}, c);
        }
    }
  }

 private:
  struct Tile {
    uint8_t bits[kTileCells * kTileCells / 4] = {};
    int get(int i, int j) const noexcept {
      const int k = j * kTileCells + i;
      return (bits[k >> 2] >> ((k & 3) * 2)) & 3;
    }
    void inc(int i, int j) noexcept;
  };
  static uint64_t key(int tx, int ty) noexcept {
    return (static_cast<uint64_t>(static_cast<uint32_t>(tx)) << 32) | static_cast<uint32_t>(ty);
  }
  Tile& tile(int tx, int ty);
  const Tile* find(int tx, int ty) const noexcept;
  void paint_cell(int cx, int cy);

  double cell_m_;
  std::unordered_map<uint64_t, std::unique_ptr<Tile>> tiles_;
};

}  // namespace spray::field
