#pragma once
/// @file CellGrid.hpp
/// Cells of at least a given size spanning a box, with the particles binned by cell. Its storage
/// is O(particles), whatever the box: offsets per cell when the box has few cells per particle,
/// else the occupied cells alone, found by binary search (a sparse box of metres holding a few
/// spheres has 1e9 cells of a sphere's size).
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/Domain.hpp"
#include "engine/core/Types.hpp"

namespace poreflow::engine {

class CellGrid {
 public:
  using CellKey = std::uint64_t;
  /// Cells per axis at most, so that a key (x fastest, then y, then z) fits in 64 bits.
  static constexpr std::int64_t kMaxCellsPerAxis = std::int64_t{1} << 20;

  /// Sets the cells of at least `cell_size_m` spanning the box (one cell when the size is 0).
  /// Particles outside the box along an open or walled axis belong to the edge cells, which
  /// keeps a search of the 27 cells around a particle exact.
  void shape(const Box& box, double cell_size_m);
  /// Bins the positions: members() lists the particles by cell key, then by index.
  void bin(const double* x, const double* y, const double* z, std::size_t n);

  std::int64_t cells(int axis) const { return m_cells[static_cast<std::size_t>(axis)]; }
  CellKey cellOf(double x, double y, double z) const;
  CellKey key(const std::array<std::int64_t, 3>& c) const {
    return (static_cast<CellKey>(c[2]) * static_cast<CellKey>(m_cells[1]) + static_cast<CellKey>(c[1])) *
               static_cast<CellKey>(m_cells[0]) +
           static_cast<CellKey>(c[0]);
  }
  std::array<std::int64_t, 3> coords(CellKey k) const;

  /// The binned particles' cell keys, by particle index.
  const std::vector<CellKey>& cellOfParticle() const { return m_cell_of; }
  const std::vector<ParticleIndex>& members() const { return m_members; }
  /// The members of cell k, as [first, second) into members().
  std::pair<std::size_t, std::size_t> range(CellKey k) const;
  /// Cells the grid keeps offsets for: every cell when dense, the occupied ones when sparse.
  std::size_t storedCells() const {
    if (!m_dense) return m_occupied.size();
    return m_start.empty() ? 0 : m_start.size() - 1;  // nothing binned yet
  }

 private:
  std::uint64_t count() const;
  std::int64_t axisCell(double p, int axis) const;

  std::array<std::int64_t, 3> m_cells{1, 1, 1};
  Vec3 m_lo_m = Vec3::Zero();
  Vec3 m_inv_cell_m = Vec3::Ones();
  bool m_dense = true;
  // Dense: m_start[k] is the first member of cell k. Sparse: m_start[s] is the first member of
  // the occupied cell m_occupied[s]. Kept between bins: a dense grid can hold 1e5 cells, and
  // allocating it anew at every build costs page faults (a falling system rebuilds every ~10
  // steps).
  std::vector<std::size_t> m_start, m_fill;
  std::vector<CellKey> m_occupied, m_cell_of;
  std::vector<std::pair<CellKey, ParticleIndex>> m_sorted;
  std::vector<ParticleIndex> m_members;
};

}  // namespace poreflow::engine
