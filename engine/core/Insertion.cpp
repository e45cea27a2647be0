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

ParticleId insertRandom(Simulation& sim, const InsertionSpec& spec) {
  const double r = spec.radius_m;
  if (!(std::isfinite(r) && r > 0)) throw InputError("insert: radius_m must be a positive number");
  if (!(spec.gap_fraction >= 0)) throw InputError("insert: gap_fraction must be >= 0");
  Vec3 lo = spec.region_lo_m + Vec3::Constant(r);
  Vec3 hi = spec.region_hi_m - Vec3::Constant(r);
  const Box& box = sim.config().box;
  for (int a = 0; a < 3; ++a) {
    if (box.periodic(a)) {  // across a periodic axis the region may span the whole box
      lo[a] = std::max(spec.region_lo_m[a], box.lo_m[a]);
      hi[a] = std::min(spec.region_hi_m[a], box.hi_m[a]);
    }
    if (!(hi[a] > lo[a]))
      throw InputError("insert: the region is smaller than one sphere along axis " + std::to_string(a));
  }
  // Hash grid of cell size min_dist over all spheres present (existing ones included).
  const ParticleStore& p = sim.particles();
  double r_max = r;
  for (double q : p.radius) r_max = std::max(r_max, q);
  const double cell = r + r_max + 2.0 * r * spec.gap_fraction;
  const double len[3] = {box.length(0), box.length(1), box.length(2)};
  int ncell[3];
  for (int a = 0; a < 3; ++a) ncell[a] = std::max(1, static_cast<int>(std::floor(len[a] / cell)));
  auto cellIndex = [&](const Vec3& q, int a) {
    int k = static_cast<int>(std::floor((q[a] - box.lo_m[a]) / len[a] * ncell[a]));
    if (box.periodic(a)) return ((k % ncell[a]) + ncell[a]) % ncell[a];
    return std::clamp(k, -1, ncell[a]);  // outside the box: one shell of extra cells
  };
  auto key = [](int i, int j, int k) {
    return (static_cast<std::int64_t>(k + 2) << 42) | (static_cast<std::int64_t>(j + 2) << 21) |
           static_cast<std::int64_t>(i + 2);
  };
  struct Entry {
    Vec3 x;
    double radius;
  };
  std::unordered_map<std::int64_t, std::vector<Entry>> grid;
  auto put = [&](const Vec3& q, double rad) {
    grid[key(cellIndex(q, 0), cellIndex(q, 1), cellIndex(q, 2))].push_back({q, rad});
  };
  for (std::size_t i = 0; i < p.size(); ++i) put(p.position(static_cast<ParticleIndex>(i)), p.radius[i]);

  auto overlapsWall = [&](const Vec3& q) {
    for (const auto& w : sim.walls())
      if ((q - w.point_m).dot(w.normal) < r) return true;
    return false;
  };
  // The frame, if any: a sphere must not start inside a strut (it would be shot out).
  // The simulation's grid serves when it reaches this far (re-insertion during a run); else one
  // is built for this call.
  const frame::Frame* frame_parts = sim.frame();
  std::unique_ptr<frame::FrameGrid> own_grid;
  const frame::FrameGrid* frame_grid = frame_parts ? sim.frameGridCovering(r) : nullptr;
  if (frame_parts && !frame_grid) {
    own_grid = std::make_unique<frame::FrameGrid>(*frame_parts, std::max(4.0 * r, 0.5e-3), r);
    frame_grid = own_grid.get();
  }
  auto free = [&](const Vec3& q) {
    if (overlapsWall(q)) return false;
    if (frame_grid && frame::sphereOverlapsFrame(*frame_parts, *frame_grid, q, r)) return false;
    const int c[3] = {cellIndex(q, 0), cellIndex(q, 1), cellIndex(q, 2)};
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int k[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
          for (int a = 0; a < 3; ++a)
            if (box.periodic(a)) k[a] = ((k[a] % ncell[a]) + ncell[a]) % ncell[a];
          auto it = grid.find(key(k[0], k[1], k[2]));
          if (it == grid.end()) continue;
          for (const Entry& e : it->second) {
            Vec3 d = q - e.x;
            for (int a = 0; a < 3; ++a)
              if (box.periodic(a)) d[a] -= len[a] * std::round(d[a] / len[a]);
            const double need = r + e.radius + spec.gap_fraction * r;
            if (d.squaredNorm() < need * need) return false;
          }
        }
    return true;
  };

  Rng& rng = sim.rng();
  const ParticleId first = sim.nextId();
  for (std::size_t placed = 0; placed < spec.count; ++placed) {
    bool ok = false;
    for (std::size_t attempt = 0; attempt < spec.attempts_per_sphere; ++attempt) {
      const Vec3 q(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
      if (!free(q)) continue;
      sim.addParticle(q, Vec3::Zero(), Vec3::Zero(), r, spec.material);
      put(q, r);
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
