#include "engine/core/NeighbourList.hpp"

#include <algorithm>
#include <cmath>

namespace poreflow::engine {

std::size_t NeighbourList::Grid::cellOf(double x, double y, double z) const {
  const double p[3] = {x, y, z};
  std::size_t c[3];
  for (int a = 0; a < 3; ++a) {
    int k = static_cast<int>(std::floor((p[a] - lo_m[a]) * inv_cell_m[a]));
    k = std::clamp(k, 0, cells[static_cast<std::size_t>(a)] - 1);
    c[a] = static_cast<std::size_t>(k);
  }
  return (c[2] * static_cast<std::size_t>(cells[1]) + c[1]) * static_cast<std::size_t>(cells[0]) + c[0];
}

NeighbourList::Grid NeighbourList::makeGrid(const Box& box, double cell_size_m) {
  Grid g;
  g.lo_m = box.lo_m;
  for (int a = 0; a < 3; ++a) {
    const double len = box.length(a);
    // Cap the grid so that a tiny cell size in a huge box cannot exhaust memory; without
    // particles (cell size 0) one cell will do.
    const double fit = cell_size_m > 0.0 ? std::floor(len / cell_size_m) : 1.0;
    const int n = static_cast<int>(std::clamp(fit, 1.0, 1024.0));
    g.cells[static_cast<std::size_t>(a)] = n;
    g.inv_cell_m[a] = n / len;
  }
  return g;
}

std::vector<ParticleIndex> NeighbourList::cellOrder(const Grid& grid, const double* x, const double* y, const double* z,
                                                    std::size_t n) {
  auto& cell = m_scratch_cell;
  auto& start = m_scratch_start;
  cell.resize(n);
  start.assign(grid.count() + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = grid.cellOf(x[i], y[i], z[i]);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < grid.count(); ++c) start[c + 1] += start[c];
  std::vector<ParticleIndex> order(n);
  for (std::size_t i = 0; i < n; ++i) order[start[cell[i]]++] = static_cast<ParticleIndex>(i);
  return order;
}

void NeighbourList::build(const double* x, const double* y, const double* z, const double* radius, std::size_t n,
                          const Box& box, double skin_m, ThreadPool& pool) {
  m_skin = skin_m;
  m_ref_x.assign(x, x + n);
  m_ref_y.assign(y, y + n);
  m_ref_z.assign(z, z + n);

  double r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) r_max = std::max(r_max, radius[i]);
  const Grid grid = makeGrid(box, 2.0 * r_max + skin_m);

  // Bin (counting sort) without moving particles.
  auto& cell_start = m_scratch_start;
  auto& cell_of = m_scratch_cell_of;
  cell_start.assign(grid.count() + 1, 0);
  cell_of.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_of[i] = static_cast<std::uint32_t>(grid.cellOf(x[i], y[i], z[i]));
    ++cell_start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < grid.count(); ++c) cell_start[c + 1] += cell_start[c];
  auto& cell_members = m_scratch_members;
  cell_members.resize(n);
  {
    auto& fill = m_scratch_fill;
    fill.assign(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_members[fill[cell_of[i]]++] = static_cast<ParticleIndex>(i);
  }

  // Neighbour cell offsets per axis: wrapped on periodic axes, deduplicated when the grid has
  // fewer than three cells so that no pair is found twice.
  const bool per[3] = {box.periodic(0), box.periodic(1), box.periodic(2)};
  const double len[3] = {box.length(0), box.length(1), box.length(2)};

  const int threads = pool.threads();
  std::vector<std::vector<ParticleIndex>> local(static_cast<std::size_t>(threads));
  std::vector<PairIndex> count(n, 0);
  pool.parallelFor(n, [&](std::size_t b, std::size_t e, int t) {
    auto& out = local[static_cast<std::size_t>(t)];
    out.clear();
    std::vector<std::size_t> neighbour_cells;
    neighbour_cells.reserve(27);
    for (std::size_t i = b; i < e; ++i) {
      const std::size_t ci = cell_of[i];
      int c[3];
      c[0] = static_cast<int>(ci % static_cast<std::size_t>(grid.cells[0]));
      c[1] = static_cast<int>((ci / static_cast<std::size_t>(grid.cells[0])) % static_cast<std::size_t>(grid.cells[1]));
      c[2] = static_cast<int>(ci / (static_cast<std::size_t>(grid.cells[0]) * static_cast<std::size_t>(grid.cells[1])));
      neighbour_cells.clear();
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int d[3] = {dx, dy, dz};
            int k[3];
            bool ok = true;
            for (int a = 0; a < 3; ++a) {
              const int nc = grid.cells[static_cast<std::size_t>(a)];
              k[a] = c[a] + d[a];
              if (k[a] < 0 || k[a] >= nc) {
                if (per[a] && nc >= 3) k[a] = (k[a] + nc) % nc;
                else {
                  ok = false;
                  break;
                }
              }
            }
            if (!ok) continue;
            const std::size_t cell = (static_cast<std::size_t>(k[2]) * static_cast<std::size_t>(grid.cells[1]) +
                                      static_cast<std::size_t>(k[1])) *
                                         static_cast<std::size_t>(grid.cells[0]) +
                                     static_cast<std::size_t>(k[0]);
            if (std::find(neighbour_cells.begin(), neighbour_cells.end(), cell) == neighbour_cells.end())
              neighbour_cells.push_back(cell);
          }
      const std::size_t before = out.size();
      for (std::size_t cell : neighbour_cells) {
        for (std::size_t m = cell_start[cell]; m < cell_start[cell + 1]; ++m) {
          const ParticleIndex j = cell_members[m];
          if (j <= i) continue;
          double d[3] = {x[i] - x[j], y[i] - y[j], z[i] - z[j]};
          for (int a = 0; a < 3; ++a)
            if (per[a]) d[a] = minimumImage(d[a], len[a]);
          const double cut = radius[i] + radius[j] + skin_m;
          if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut) out.push_back(j);
        }
      }
      // Visiting order depends only on positions; sort anyway so that rows read in j order.
      std::sort(out.begin() + static_cast<std::ptrdiff_t>(before), out.end());
      count[i] = out.size() - before;
    }
  });

  m_row_start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) m_row_start[i + 1] = m_row_start[i] + count[i];
  m_neighbour.clear();
  m_neighbour.reserve(m_row_start[n]);
  for (auto& part : local) m_neighbour.insert(m_neighbour.end(), part.begin(), part.end());
  m_history.assign(m_neighbour.size(), Vec3::Zero());

  m_trans_start.assign(n + 1, 0);
  for (ParticleIndex j : m_neighbour) ++m_trans_start[j + 1];
  for (std::size_t i = 0; i < n; ++i) m_trans_start[i + 1] += m_trans_start[i];
  m_trans_pair.resize(m_neighbour.size());
  std::vector<PairIndex> fill(m_trans_start.begin(), m_trans_start.end() - 1);
  for (PairIndex k = 0; k < m_neighbour.size(); ++k) {
    m_trans_pair[fill[m_neighbour[k]]++] = k;
  }
}

std::vector<HistoryEntry> NeighbourList::collectHistory(const std::vector<ParticleId>& ids) const {
  std::vector<HistoryEntry> saved;
  const std::size_t n = particleCount();
  for (std::size_t i = 0; i < n; ++i)
    for (PairIndex k = m_row_start[i]; k < m_row_start[i + 1]; ++k) {
      const Vec3& h = m_history[k];
      if (h.x() == 0.0 && h.y() == 0.0 && h.z() == 0.0) continue;
      const ParticleId a = ids[i], b = ids[m_neighbour[k]];
      saved.push_back({pairKey(a, b), a < b ? h : Vec3(-h)});
    }
  std::sort(saved.begin(), saved.end(), [](const HistoryEntry& l, const HistoryEntry& r) { return l.key < r.key; });
  return saved;
}

void NeighbourList::restoreHistory(const std::vector<HistoryEntry>& saved, const std::vector<ParticleId>& ids) {
  if (saved.empty()) return;
  const std::size_t n = particleCount();
  for (std::size_t i = 0; i < n; ++i)
    for (PairIndex k = m_row_start[i]; k < m_row_start[i + 1]; ++k) {
      const ParticleId a = ids[i], b = ids[m_neighbour[k]];
      const std::uint64_t key = pairKey(a, b);
      auto it = std::lower_bound(saved.begin(), saved.end(), key,
                                 [](const HistoryEntry& e, std::uint64_t v) { return e.key < v; });
      if (it != saved.end() && it->key == key) m_history[k] = a < b ? it->delta_t_m : Vec3(-it->delta_t_m);
    }
}

}  // namespace poreflow::engine
