#include "engine/core/CellGrid.hpp"

#include <algorithm>
#include <cmath>

namespace poreflow::engine {

namespace {
// Offsets per cell are kept while the cells number at most this many per particle (plus a
// floor for small systems); beyond it the grid keeps the occupied cells only.
constexpr std::uint64_t kDenseCellsPerParticle = 8;
constexpr std::uint64_t kDenseCellsFloor = 1 << 16;
}  // namespace

void CellGrid::shape(const Box& box, double cell_size_m) {
  m_lo_m = box.lo_m;
  for (int a = 0; a < 3; ++a) {
    const double len = box.length(a);
    const double fit = cell_size_m > 0.0 ? std::floor(len / cell_size_m) : 1.0;
    const double n = std::clamp(fit, 1.0, static_cast<double>(kMaxCellsPerAxis));
    m_cells[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(n);
    m_inv_cell_m[a] = n / len;
  }
}

std::uint64_t CellGrid::count() const {
  return static_cast<std::uint64_t>(m_cells[0]) * static_cast<std::uint64_t>(m_cells[1]) *
         static_cast<std::uint64_t>(m_cells[2]);
}

std::int64_t CellGrid::axisCell(double p, int axis) const {
  const double f = std::floor((p - m_lo_m[axis]) * m_inv_cell_m[axis]);
  const std::int64_t top = m_cells[static_cast<std::size_t>(axis)] - 1;
  if (!(f > 0.0)) return 0;  // below the box, or not a number
  return f < static_cast<double>(top) ? static_cast<std::int64_t>(f) : top;
}

CellGrid::CellKey CellGrid::cellOf(double x, double y, double z) const {
  return key({axisCell(x, 0), axisCell(y, 1), axisCell(z, 2)});
}

std::array<std::int64_t, 3> CellGrid::coords(CellKey k) const {
  const auto nx = static_cast<CellKey>(m_cells[0]), ny = static_cast<CellKey>(m_cells[1]);
  return {static_cast<std::int64_t>(k % nx), static_cast<std::int64_t>((k / nx) % ny),
          static_cast<std::int64_t>(k / (nx * ny))};
}

void CellGrid::bin(const double* x, const double* y, const double* z, std::size_t n) {
  m_cell_of.resize(n);
  for (std::size_t i = 0; i < n; ++i) m_cell_of[i] = cellOf(x[i], y[i], z[i]);
  m_members.resize(n);
  m_dense = count() <= kDenseCellsPerParticle * n + kDenseCellsFloor;
  if (m_dense) {  // counting sort, stable by index
    m_start.assign(count() + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++m_start[m_cell_of[i] + 1];
    for (std::size_t c = 0; c + 1 < m_start.size(); ++c) m_start[c + 1] += m_start[c];
    m_fill.assign(m_start.begin(), m_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) m_members[m_fill[m_cell_of[i]]++] = static_cast<ParticleIndex>(i);
    m_occupied.clear();
    return;
  }
  m_sorted.resize(n);
  for (std::size_t i = 0; i < n; ++i) m_sorted[i] = {m_cell_of[i], static_cast<ParticleIndex>(i)};
  std::sort(m_sorted.begin(), m_sorted.end());
  m_occupied.clear();
  m_start.clear();
  for (std::size_t m = 0; m < n; ++m) {
    m_members[m] = m_sorted[m].second;
    if (m == 0 || m_sorted[m].first != m_sorted[m - 1].first) {
      m_occupied.push_back(m_sorted[m].first);
      m_start.push_back(m);
    }
  }
  m_start.push_back(n);
}

std::pair<std::size_t, std::size_t> CellGrid::range(CellKey k) const {
  if (m_dense) return {m_start[k], m_start[k + 1]};
  const auto it = std::lower_bound(m_occupied.begin(), m_occupied.end(), k);
  if (it == m_occupied.end() || *it != k) return {0, 0};
  const auto s = static_cast<std::size_t>(it - m_occupied.begin());
  return {m_start[s], m_start[s + 1]};
}

}  // namespace poreflow::engine
