#include "engine/frame/FrameVolume.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Rng.hpp"
#include "engine/core/frame/FrameGrid.hpp"

namespace poreflow::engine::frame {

namespace {

/// Nearest seed by growing rings of a uniform grid: after rings 0..R every seed not yet seen is
/// at least R cells away, so the search stops once the best distance is below that.
class SeedLocator {
 public:
  /// With a periodic frame the seeds' images at y -+ Ly are searched too (nearest() returns the
  /// original's index), so a point near a y face finds its cell across it.
  explicit SeedLocator(const Frame& f) : m_seeds(f.seeds_m), m_lo(f.lo_m), m_count(f.seeds_m.size()) {
    Vec3 hi = f.hi_m;
    if (f.periodic_y) {
      const double ly = f.hi_m.y() - f.lo_m.y();
      for (double shift : {-ly, ly})
        for (std::size_t k = 0; k < m_count; ++k) m_seeds.push_back(f.seeds_m[k] + Vec3(0, shift, 0));
      m_lo.y() -= ly;
      hi.y() += ly;
    }
    const Vec3 size = hi - m_lo;
    const double cell =
        std::cbrt(size.x() * size.y() * size.z() / static_cast<double>(std::max<std::size_t>(1, m_seeds.size())));
    for (int a = 0; a < 3; ++a) {
      m_n[a] = std::max(1, static_cast<int>(std::floor(size[a] / cell)));
      m_cell[a] = size[a] / m_n[a];
    }
    m_min_cell = std::min({m_cell[0], m_cell[1], m_cell[2]});
    std::vector<std::size_t> count(static_cast<std::size_t>(m_n[0]) * m_n[1] * m_n[2] + 1, 0);
    std::vector<std::size_t> cell_of(m_seeds.size());
    for (std::size_t s = 0; s < m_seeds.size(); ++s) {
      cell_of[s] = index(coords(m_seeds[s]));
      ++count[cell_of[s] + 1];
    }
    for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    m_start = count;
    m_items.resize(m_seeds.size());
    for (std::size_t s = 0; s < m_seeds.size(); ++s) m_items[count[cell_of[s]]++] = static_cast<std::uint32_t>(s);
  }

  std::size_t nearest(const Vec3& p) const {
    const auto c = coords(p);
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_seed = 0;
    const int max_ring = std::max({m_n[0], m_n[1], m_n[2]});
    for (int ring = 0; ring <= max_ring; ++ring) {
      for (int z = c[2] - ring; z <= c[2] + ring; ++z)
        for (int y = c[1] - ring; y <= c[1] + ring; ++y)
          for (int x = c[0] - ring; x <= c[0] + ring; ++x) {
            if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != ring) continue;
            if (x < 0 || y < 0 || z < 0 || x >= m_n[0] || y >= m_n[1] || z >= m_n[2]) continue;
            const std::size_t cell = index({x, y, z});
            for (std::size_t q = m_start[cell]; q < m_start[cell + 1]; ++q) {
              const std::uint32_t s = m_items[q];
              const double d2 = (m_seeds[s] - p).squaredNorm();
              if (d2 < best || (d2 == best && s < best_seed)) {
                best = d2;
                best_seed = s;
              }
            }
          }
      const double reach = ring * m_min_cell;  // no unseen seed is closer than this
      if (best <= reach * reach) break;
    }
    return best_seed % m_count;
  }

 private:
  std::array<int, 3> coords(const Vec3& p) const {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a)
      c[static_cast<std::size_t>(a)] =
          std::clamp(static_cast<int>(std::floor((p[a] - m_lo[a]) / m_cell[a])), 0, m_n[a] - 1);
    return c;
  }
  std::size_t index(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[2]) * m_n[1] + c[1]) * m_n[0] + c[0];
  }

  std::vector<Vec3> m_seeds;
  Vec3 m_lo;
  std::size_t m_count;  ///< seeds without their images
  int m_n[3];
  double m_cell[3];
  double m_min_cell;
  std::vector<std::size_t> m_start;
  std::vector<std::uint32_t> m_items;
};

}  // namespace

FrameVolumes measureFrameVolumes(const Frame& frame, std::size_t samples, std::uint64_t seed) {
  if (samples < 1000) throw InputError("frame volumes: at least 1000 Monte Carlo samples are needed");
  if (frame.seeds_m.empty()) throw InputError("frame volumes: the frame has no cells");
  if (frame.cell_volumes_m3.size() != frame.seeds_m.size())
    throw InputError("frame volumes: the frame lacks its cells' volumes");
  FrameVolumes out;
  out.samples = samples;
  out.cells = frame.seeds_m.size();
  out.box_m3 = frame.boxVolume_m3();
  double r_max = 0.0;
  for (const auto& s : frame.struts) r_max = std::max(r_max, s.end_radius_m);
  const FrameGrid grid(frame, std::max(4.0 * r_max, 1e-6));
  const SeedLocator locate(frame);

  Rng rng(seed);
  std::vector<std::size_t> frame_hits(out.cells, 0);  // samples inside the frame, per cell
  std::size_t frame_total = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = rng.uniform(frame.lo_m[a], frame.hi_m[a]);
    if (!grid.inside(p)) continue;
    ++frame_total;
    ++frame_hits[locate.nearest(p)];
  }
  const double n = static_cast<double>(samples);
  const double f = static_cast<double>(frame_total) / n;
  out.frame_m3 = out.box_m3 * f;
  out.frame_stderr_m3 = out.box_m3 * std::sqrt(f * (1.0 - f) / n);
  // V_p = the cell's exact volume less its share of the frame, which alone is sampled.
  out.pore_m3.resize(out.cells);
  double sum = 0.0, sum2 = 0.0, noise = 0.0;
  for (std::size_t c = 0; c < out.cells; ++c) {
    const double q = static_cast<double>(frame_hits[c]) / n;
    out.pore_m3[c] = frame.cell_volumes_m3[c] - out.box_m3 * q;
    sum += out.pore_m3[c];
    sum2 += out.pore_m3[c] * out.pore_m3[c];
    noise += out.box_m3 * out.box_m3 * q * (1.0 - q) / n;  // binomial variance of this V_p
  }
  const double cells = static_cast<double>(out.cells);
  out.mean_pore_m3 = sum / cells;
  const double variance = std::max(0.0, sum2 / cells - out.mean_pore_m3 * out.mean_pore_m3 - noise / cells);
  out.std_pore_m3 = std::sqrt(variance);
  out.pore_size_m = std::cbrt(6.0 * (out.box_m3 - out.frame_m3) / (kPi * cells));
  return out;
}

}  // namespace poreflow::engine::frame
