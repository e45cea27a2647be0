#include "engine/core/NeighbourList.hpp"

#include <algorithm>
#include <cmath>

namespace poreflow::engine {

namespace {

/// The cells around cell c (itself included), wrapped on periodic axes of at least three cells.
/// Each is listed once, so that no pair is found twice: wrapping maps c - 1 and c + 1 to
/// different cells when an axis has three or more, and an axis of fewer wraps nothing (what lies
/// beyond it is the cell itself or the other of two, already in range).
void stencil(const CellGrid& grid, const std::array<std::int64_t, 3>& c, const bool per[3],
             std::vector<CellGrid::CellKey>& out) {
  out.clear();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const std::int64_t d[3] = {dx, dy, dz};
        std::array<std::int64_t, 3> k{};
        bool inside = true;
        for (std::size_t a = 0; a < 3 && inside; ++a) {
          const std::int64_t nc = grid.cells(static_cast<int>(a));
          k[a] = c[a] + d[a];
          if (k[a] >= 0 && k[a] < nc) continue;
          if (per[a] && nc >= 3) k[a] = (k[a] + nc) % nc;
          else inside = false;
        }
        if (!inside) continue;
        out.push_back(grid.key(k));
      }
}

}  // namespace

std::vector<ParticleIndex> NeighbourList::cellOrder(const Box& box, double cell_size_m, const double* x,
                                                    const double* y, const double* z, std::size_t n) {
  m_grid.shape(box, cell_size_m);
  m_grid.bin(x, y, z, n);
  return m_grid.members();
}

void NeighbourList::build(const double* x, const double* y, const double* z, const double* radius, std::size_t n,
                          const Box& box, double skin_m, ThreadPool& pool) {
  m_skin = skin_m;
  m_ref_x.assign(x, x + n);
  m_ref_y.assign(y, y + n);
  m_ref_z.assign(z, z + n);

  double r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) r_max = std::max(r_max, radius[i]);
  m_grid.shape(box, 2.0 * r_max + skin_m);
  m_grid.bin(x, y, z, n);
  const CellGrid& grid = m_grid;

  const bool per[3] = {box.periodic(0), box.periodic(1), box.periodic(2)};
  const double len[3] = {box.length(0), box.length(1), box.length(2)};

  const int threads = pool.threads();
  std::vector<std::vector<ParticleIndex>> local(static_cast<std::size_t>(threads));
  std::vector<PairIndex> count(n, 0);
  pool.parallelFor(n, [&](std::size_t b, std::size_t e, int t) {
    auto& out = local[static_cast<std::size_t>(t)];
    out.clear();
    std::vector<CellGrid::CellKey> neighbour_cells;
    neighbour_cells.reserve(27);
    std::vector<ParticleIndex> row(64);  // one particle's neighbours, before they join `out`
    const ParticleIndex* members = grid.members().data();
    for (std::size_t i = b; i < e; ++i) {
      const auto c = grid.coords(grid.cellOfParticle()[i]);
      stencil(grid, c, per, neighbour_cells);
      std::size_t kept = 0;
      for (const CellGrid::CellKey cell : neighbour_cells) {
        const auto [first, last] = grid.range(cell);
        // A cell's members are in index order: a pair is listed by its lower index, so those up
        // to i are passed over at once rather than tested one by one. In a spatially sorted store
        // the cells before i's hold lower indices only and those after it higher ones.
        const auto self = static_cast<ParticleIndex>(i);
        if (first == last || members[last - 1] <= self) continue;  // a cell numbered before i's: nothing
        const ParticleIndex* m =
            members[first] > self ? members + first : std::upper_bound(members + first, members + last, self);
        const auto candidates = static_cast<std::size_t>(members + last - m);
        if (row.size() < kept + candidates) row.resize(2 * (kept + candidates));
        for (; m != members + last; ++m) {
          const ParticleIndex j = *m;
          double d[3] = {x[i] - x[j], y[i] - y[j], z[i] - z[j]};
          for (int a = 0; a < 3; ++a)
            if (per[a]) d[a] = minimumImage(d[a], len[a]);
          const double cut = radius[i] + radius[j] + skin_m;
          row[kept] = j;  // written always, kept by moving on: most candidates fail, unpredictably
          kept += d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut;
        }
      }
      // Rows read in j order. The cells are visited by key and a spatially sorted store numbers
      // its particles by cell, so a row is nearly always in order already.
      if (!std::is_sorted(row.begin(), row.begin() + static_cast<std::ptrdiff_t>(kept)))
        std::sort(row.begin(), row.begin() + static_cast<std::ptrdiff_t>(kept));
      out.insert(out.end(), row.begin(), row.begin() + static_cast<std::ptrdiff_t>(kept));
      count[i] = kept;
    }
  });

  m_row_start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) m_row_start[i + 1] = m_row_start[i] + count[i];
  m_neighbour.clear();
  m_neighbour.reserve(m_row_start[n]);
  for (auto& part : local) m_neighbour.insert(m_neighbour.end(), part.begin(), part.end());

  m_trans_start.assign(n + 1, 0);
  for (ParticleIndex j : m_neighbour) ++m_trans_start[j + 1];
  for (std::size_t i = 0; i < n; ++i) m_trans_start[i + 1] += m_trans_start[i];
  m_trans_pair.resize(m_neighbour.size());
  std::vector<PairIndex> fill(m_trans_start.begin(), m_trans_start.end() - 1);
  for (PairIndex k = 0; k < m_neighbour.size(); ++k) {
    m_trans_pair[fill[m_neighbour[k]]++] = k;
  }
}

}  // namespace poreflow::engine
