#pragma once
/// @file NeighbourList.hpp
/// Cell list (CellGrid) plus Verlet list with a skin, as a half list in CSR form (pairs i<j by
/// index), with a transposed index (the pairs in which a particle is the second one). The
/// pairs' contact history is kept parallel to them by ContactState.
#include <vector>

#include "engine/core/CellGrid.hpp"
#include "engine/core/Domain.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/Types.hpp"

namespace poreflow::engine {

class NeighbourList {
 public:
  /// Stable order of the particles by cell of at least `cell_size_m`: order[k] is the old index
  /// of the particle that goes to k. Applied to the store before build() it gives a spatially
  /// sorted store (cache locality) and leaves build() sorting nothing.
  std::vector<ParticleIndex> cellOrder(const Box& box, double cell_size_m, const double* x, const double* y,
                                       const double* z, std::size_t n);

  /// Builds the pairs (i, j>i) whose distance (minimum image on periodic axes) is below
  /// r_i + r_j + skin, from the given positions, which become the reference positions for
  /// needsRebuild(). A pure function of its inputs, so a list rebuilt from saved reference
  /// positions is the very same list.
  void build(const double* x, const double* y, const double* z, const double* radius, std::size_t n, const Box& box,
             double skin_m, ThreadPool& pool);

  /// The cells of the last sort or build.
  const CellGrid& grid() const { return m_grid; }

  std::size_t particleCount() const { return m_row_start.empty() ? 0 : m_row_start.size() - 1; }
  std::size_t pairCount() const { return m_neighbour.size(); }
  double skin() const { return m_skin; }

  // CSR: pairs of row i are [rowStart(i), rowStart(i+1)); neighbour(k) is j.
  const std::vector<PairIndex>& rowStart() const { return m_row_start; }
  const std::vector<ParticleIndex>& neighbours() const { return m_neighbour; }
  // Transposed: the pairs in which i is the second particle, as indices into the pair arrays.
  const std::vector<PairIndex>& transposedStart() const { return m_trans_start; }
  const std::vector<PairIndex>& transposedPairs() const { return m_trans_pair; }

  /// Reference positions (those of the last build).
  const std::vector<double>& refX() const { return m_ref_x; }
  const std::vector<double>& refY() const { return m_ref_y; }
  const std::vector<double>& refZ() const { return m_ref_z; }

 private:
  double m_skin = 0.0;
  std::vector<PairIndex> m_row_start;
  std::vector<ParticleIndex> m_neighbour;
  std::vector<PairIndex> m_trans_start;
  std::vector<PairIndex> m_trans_pair;
  CellGrid m_grid;  // the cells of the last sort or build, kept for their storage
  std::vector<double> m_ref_x, m_ref_y, m_ref_z;
};

}  // namespace poreflow::engine
