#include "engine/core/Insertion.hpp"

#include <cmath>
#include <memory>
#include <sstream>
#include <unordered_map>

#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/frame/FrameContact.hpp"
#include "engine/core/frame/FrameGrid.hpp"

namespace poreflow::engine {

namespace {

/// The box where the sphere centres may lie: the region shrunk by r, except across a periodic
/// axis, where the region may span the whole box.
struct CentreRegion {
  Vec3 lo_m, hi_m;
};

CentreRegion centreRegion(const InsertionSpec& spec, const Box& box) {
  const double r = spec.radius_m;
  CentreRegion c{spec.region_lo_m + Vec3::Constant(r), spec.region_hi_m - Vec3::Constant(r)};
  for (int a = 0; a < 3; ++a) {
    if (box.periodic(a)) {
      c.lo_m[a] = std::max(spec.region_lo_m[a], box.lo_m[a]);
      c.hi_m[a] = std::min(spec.region_hi_m[a], box.hi_m[a]);
    }
    if (!(c.hi_m[a] > c.lo_m[a]))
      throw InputError("insert: the region is smaller than one sphere along axis " + std::to_string(a));
  }
  return c;
}

/// Hash grid of all spheres present (existing ones included), of a cell size at least the
/// largest centre distance that needs checking, so a candidate looks at its 27 neighbour cells.
class SphereHashGrid {
 public:
  SphereHashGrid(const Box& box, double cell_m) : m_box(box), m_len{box.length(0), box.length(1), box.length(2)} {
    for (int a = 0; a < 3; ++a) m_ncell[a] = std::max(1, static_cast<int>(std::floor(m_len[a] / cell_m)));
  }

  void put(const Vec3& q, double radius_m) {
    m_cells[key(cellIndex(q, 0), cellIndex(q, 1), cellIndex(q, 2))].push_back({q, radius_m});
  }

  /// Whether a sphere of radius r at q comes within gap_fraction r of a sphere in the grid
  /// (minimum image across periodic axes).
  bool overlaps(const Vec3& q, double r, double gap_fraction) const {
    const int c[3] = {cellIndex(q, 0), cellIndex(q, 1), cellIndex(q, 2)};
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int k[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
          for (int a = 0; a < 3; ++a)
            if (m_box.periodic(a)) k[a] = ((k[a] % m_ncell[a]) + m_ncell[a]) % m_ncell[a];
          auto it = m_cells.find(key(k[0], k[1], k[2]));
          if (it == m_cells.end()) continue;
          for (const Entry& e : it->second) {
            Vec3 d = q - e.x;
            for (int a = 0; a < 3; ++a)
              if (m_box.periodic(a)) d[a] -= m_len[a] * std::round(d[a] / m_len[a]);
            const double need = r + e.radius + gap_fraction * r;
            if (d.squaredNorm() < need * need) return true;
          }
        }
    return false;
  }

 private:
  struct Entry {
    Vec3 x;
    double radius;
  };

  int cellIndex(const Vec3& q, int a) const {
    int k = static_cast<int>(std::floor((q[a] - m_box.lo_m[a]) / m_len[a] * m_ncell[a]));
    if (m_box.periodic(a)) return ((k % m_ncell[a]) + m_ncell[a]) % m_ncell[a];
    return std::clamp(k, -1, m_ncell[a]);  // outside the box: one shell of extra cells
  }

  static std::int64_t key(int i, int j, int k) {
    return (static_cast<std::int64_t>(k + 2) << 42) | (static_cast<std::int64_t>(j + 2) << 21) |
           static_cast<std::int64_t>(i + 2);
  }

  const Box& m_box;
  const double m_len[3];
  int m_ncell[3];
  std::unordered_map<std::int64_t, std::vector<Entry>> m_cells;
};

bool overlapsWall(const std::vector<Wall>& walls, const Vec3& q, double r) {
  for (const auto& w : walls)
    if ((q - w.point_m).dot(w.normal) < r) return true;
  return false;
}

/// The frame, if any: a sphere must not start inside a strut (it would be shot out). The
/// simulation's grid serves when it reaches this far (re-insertion during a run); else one is
/// built for this insertion.
class FrameClearance {
 public:
  FrameClearance(const Simulation& sim, double r) : m_frame(sim.frame()), m_r(r) {
    m_grid = m_frame ? sim.frameGridCovering(r) : nullptr;
    if (m_frame && !m_grid) {
      m_own_grid = std::make_unique<frame::FrameGrid>(*m_frame, std::max(4.0 * r, 0.5e-3), r);
      m_grid = m_own_grid.get();
    }
  }

  bool overlaps(const Vec3& q) const { return m_grid && frame::sphereOverlapsFrame(*m_frame, *m_grid, q, m_r); }

 private:
  const frame::Frame* m_frame;
  double m_r;
  std::unique_ptr<frame::FrameGrid> m_own_grid;
  const frame::FrameGrid* m_grid = nullptr;
};

}  // namespace

ParticleId insertRandom(Simulation& sim, const InsertionSpec& spec) {
  const double r = spec.radius_m;
  if (!(std::isfinite(r) && r > 0)) throw InputError("insert: radius_m must be a positive number");
  if (!(spec.gap_fraction >= 0)) throw InputError("insert: gap_fraction must be >= 0");
  const Box& box = sim.config().box;
  const CentreRegion region = centreRegion(spec, box);
  const Vec3& lo = region.lo_m;
  const Vec3& hi = region.hi_m;

  const ParticleStore& p = sim.particles();
  double r_max = r;
  for (double q : p.radius) r_max = std::max(r_max, q);
  SphereHashGrid grid(box, r + r_max + 2.0 * r * spec.gap_fraction);
  for (std::size_t i = 0; i < p.size(); ++i) grid.put(p.position(static_cast<ParticleIndex>(i)), p.radius[i]);
  const double clear_r = std::max(r, spec.clearance_radius_m);
  const FrameClearance frame_clearance(sim, clear_r);
  auto free = [&](const Vec3& q) {
    return !overlapsWall(sim.walls(), q, clear_r) && !frame_clearance.overlaps(q) &&
           !grid.overlaps(q, r, spec.gap_fraction);
  };

  Rng& rng = sim.rng();
  const ParticleId first = sim.nextId();
  for (std::size_t placed = 0; placed < spec.count; ++placed) {
    bool ok = false;
    for (std::size_t attempt = 0; attempt < spec.attempts_per_sphere; ++attempt) {
      const Vec3 q(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
      if (!free(q)) continue;
      sim.addParticle(q, Vec3::Zero(), Vec3::Zero(), r, spec.material);
      grid.put(q, r);
      ok = true;
      break;
    }
    if (!ok && spec.allow_fewer) break;
    if (!ok) {
      std::ostringstream os;
      os << "insert: placed only " << placed << " of " << spec.count
         << " spheres without overlap; enlarge the region or insert fewer";
      throw InputError(os.str());
    }
  }
  return first;
}

std::size_t fillByRounds(Simulation& sim, const InsertionSpec& spec, std::uint64_t settle_steps, double min_gain,
                         int max_rounds, double* particle_steps, const std::function<bool()>& stop,
                         const std::function<void(int, std::size_t)>& round_done) {
  std::size_t placed = 0;
  for (int round = 0; round < max_rounds && placed < spec.count; ++round) {
    if (stop && stop()) break;
    InsertionSpec r = spec;
    r.count = spec.count - placed;
    r.allow_fewer = true;
    r.attempts_per_sphere = std::min<std::size_t>(spec.attempts_per_sphere, 200);
    const ParticleId first = insertRandom(sim, r);
    const std::size_t now = sim.nextId() - first;
    placed += now;
    if (round_done) round_done(round + 1, placed);
    if (static_cast<double>(now) < min_gain * static_cast<double>(spec.count)) break;
    constexpr std::uint64_t kStopCheckEvery = 1000;
    for (std::uint64_t done = 0; done < settle_steps; done += kStopCheckEvery) {
      if (stop && stop()) return placed;
      const std::uint64_t n = std::min(kStopCheckEvery, settle_steps - done);
      sim.run(n);
      if (particle_steps) *particle_steps += static_cast<double>(sim.particles().size() * n);
    }
  }
  return placed;
}

std::size_t frameFillCount(const FrameFillSpec& spec) {
  return std::min(spec.count,
                  static_cast<std::size_t>(spec.frame_phi * spec.frame_pore_volume_m3 / sphereVolume(spec.radius_m)));
}

double frameFillTop(const FrameFillSpec& spec, std::size_t in_frame, double area_m2) {
  const double rest = static_cast<double>(spec.count - in_frame);
  return spec.frame_top_m + rest * sphereVolume(spec.radius_m) / (spec.loose_phi * area_m2) + 2.0 * spec.radius_m;
}

FrameFillResult fillFrameThenAbove(Simulation& sim, const FrameFillSpec& spec) {
  const Box& box = sim.config().box;
  FrameFillResult r;
  InsertionSpec ins;
  ins.radius_m = spec.radius_m;
  ins.material = spec.material;
  ins.region_lo_m = Vec3(box.lo_m.x(), box.lo_m.y(), std::max(box.lo_m.z(), 0.0));
  ins.region_hi_m = Vec3(box.hi_m.x(), box.hi_m.y(), spec.frame_top_m);
  ins.count = frameFillCount(spec);
  if (spec.frame_top_m > ins.region_lo_m.z() && ins.count > 0)
    r.in_frame =
        fillByRounds(sim, ins, spec.round_settle_steps, 0.01, 40, &r.particle_steps, spec.stop, spec.round_done);
  if (spec.stop && spec.stop()) {
    r.stopped = true;
    return r;
  }
  const std::size_t rest = spec.count - r.in_frame;
  r.top_m = frameFillTop(spec, r.in_frame, box.length(0) * box.length(1));
  if (rest > 0) {
    ins.count = rest;
    ins.region_lo_m.z() = spec.frame_top_m;
    ins.region_hi_m.z() = r.top_m;
    insertRandom(sim, ins);
  }
  return r;
}

std::size_t growthFillInFrame(const GrowthFillSpec& spec) {
  if (spec.frame_top_m <= spec.bottom_m || spec.frame_pore_volume_m3 <= 0) return 0;
  const double fits = spec.pore_phi * spec.frame_pore_volume_m3 / sphereVolume(spec.radius_m);
  return std::min(spec.count, static_cast<std::size_t>(fits));
}

double growthFillTop(const GrowthFillSpec& spec, double area_m2) {
  const std::size_t above = spec.count - growthFillInFrame(spec);
  return std::max(spec.bottom_m, spec.frame_top_m) +
         static_cast<double>(above) * sphereVolume(spec.radius_m) / (spec.grow_phi * area_m2);
}

namespace {

/// The spheres at `radius_m`: the frame's pores at pore_phi, the rest above at grow_phi (both at full
/// size), up to top_m.
void insertForGrowth(Simulation& sim, const GrowthFillSpec& spec, double radius_m, double top_m) {
  const Box& box = sim.config().box;
  InsertionSpec ins;
  ins.radius_m = radius_m;
  ins.material = spec.material;
  ins.clearance_radius_m = spec.radius_m;
  ins.attempts_per_sphere = 5000;  // all must go in: the pores among struts are crowded
  // The frame's pores at pore_phi (the struts and walls break up a packing there, and a denser
  // start jams the growth), the rest above at grow_phi.
  const double frame_top = std::max(spec.bottom_m, spec.frame_top_m);
  ins.count = growthFillInFrame(spec);
  ins.region_lo_m = Vec3(box.lo_m.x(), box.lo_m.y(), spec.bottom_m);
  ins.region_hi_m = Vec3(box.hi_m.x(), box.hi_m.y(), frame_top + ins.radius_m);
  if (ins.count > 0) insertRandom(sim, ins);
  ins.count = spec.count - ins.count;
  ins.region_lo_m.z() = frame_top;
  ins.region_hi_m.z() = top_m + ins.radius_m;
  if (ins.count > 0) insertRandom(sim, ins);
}

}  // namespace

GrowthFillResult fillByGrowth(Simulation& sim, const GrowthFillSpec& spec) {
  if (!(spec.insert_phi > 0 && spec.insert_phi < spec.grow_phi && spec.grow_phi < 1 && spec.pore_phi > 0 &&
        spec.pore_phi < 1))
    throw InputError("fill: the packing fractions must satisfy 0 < insert_phi < grow_phi < 1 and 0 < pore_phi < 1");
  if (spec.increments < 1) throw InputError("fill: increments must be >= 1");
  if (spec.increments_done < 0 || spec.increments_done > spec.increments)
    throw InputError("fill: increments_done must lie in [0, increments]");
  const Box& box = sim.config().box;
  GrowthFillResult r;
  r.top_m = growthFillTop(spec, box.length(0) * box.length(1));
  const double inserted_radius_m = spec.radius_m * std::cbrt(spec.insert_phi / spec.grow_phi);
  if (spec.increments_done == 0) insertForGrowth(sim, spec, inserted_radius_m, r.top_m);
  // Equal factors, the last one set so that the radius ends at the full one exactly.
  const double factor = std::pow(spec.radius_m / inserted_radius_m, 1.0 / spec.increments);
  const std::uint64_t per_increment =
      std::max<std::uint64_t>(1, spec.grow_steps / static_cast<std::uint64_t>(spec.increments));
  for (int k = spec.increments_done + 1; k <= spec.increments; ++k) {
    const double now = sim.particles().radius.empty() ? spec.radius_m : sim.particles().radius[0];
    sim.scaleRadii(k == spec.increments ? spec.radius_m / now : factor);
    sim.run(per_increment);
    r.steps += per_increment;
    if (spec.increment_done) spec.increment_done(k);
    // Heard after an increment, never between the insertion and the first: a stopped fill is
    // always one that increments_done resumes.
    if (k < spec.increments && spec.stop && spec.stop()) {
      r.stopped = true;
      return r;
    }
  }
  return r;
}

SettleResult settle(Simulation& sim, const SettleSpec& spec, const std::function<bool(const SettleResult&)>& check) {
  const auto& p = sim.particles();
  const double g = sim.config().gravity_m_per_s2.norm();
  SettleResult r{false, spec.steps_done, 0.0, 0.0};
  while (r.steps < spec.max_steps) {
    sim.run(spec.check_every);
    r.steps += spec.check_every;
    const std::size_t n = p.size();
    if (n == 0) return {true, r.steps, 0.0, 0.0};
    double mgd = 0.0;
    for (std::size_t i = 0; i < n; ++i) mgd += p.mass[i] * g * 2.0 * p.radius[i];
    r.ke_per_particle_J = sim.kineticEnergy() / static_cast<double>(n);
    r.ke_ratio = r.ke_per_particle_J * static_cast<double>(n) / mgd;
    r.settled = r.steps >= spec.min_steps && r.ke_ratio < spec.ke_ratio;
    if (r.settled) {
      if (check) check(r);
      return r;
    }
    if (check && !check(r)) {
      r.stopped = true;
      return r;
    }
  }
  return r;
}

}  // namespace poreflow::engine
