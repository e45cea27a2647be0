/// @file ForceLoop.cpp
/// Simulation's force loop: every contact's force and torque, summed per particle in one fixed
/// order whatever the thread count, with the closing half kick fused in.
///
/// The order is that of one thread going through the half list row by row (pairs i < j, rows
/// sorted by j): a particle receives the j sides of the rows before its own in row order, then
/// its own row, then its walls. One thread does exactly that, adding each pair's result to both
/// particles as it goes (no per-pair buffer). With T threads each owns a contiguous chunk of
/// particles and runs the same loop over its rows. A pair whose j lies in a later chunk (a
/// "crossing" pair, a few percent of all with spatially sorted particles) is evaluated first, in
/// its own parallel phase, into a buffer; the owner of j starts its accumulators with the
/// crossings into its chunk in row order, which is where a single thread would have added them,
/// and the owner of i adds the buffered result at the pair's place in its row. Every particle
/// thus sees the same additions in the same order, and results are bitwise the same for any
/// thread count.
///
/// The rolling torques need every particle's complete tangential torque (the predicted spins,
/// RollingCdt.hpp) and run as a second sweep of the same shape. After a chunk's last sweep its
/// particles get their closing half kick in one vectorised pass (Integrator.hpp): fused into each
/// row, the kick's short dependent chain cost a free particle more than the pass does.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Integrator.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/contact/PairBatch.hpp"
#include "engine/core/frame/FrameContact.hpp"

namespace poreflow::engine {

namespace {

/// The first offending contact a thread saw: the smallest (particle, other) key wins, so the
/// message does not depend on the thread count.
struct OverlapViolation {
  bool found = false;
  ParticleIndex i = 0;
  std::size_t other = 0;  ///< particle index, or particles + wall for a wall
  double overlap_m = 0.0;
  double radius_m = 0.0;

  void record(ParticleIndex a, std::size_t b, double overlap, double radius) {
    if (found && (a > i || (a == i && b >= other))) return;
    *this = {true, a, b, overlap, radius};
  }
};

}  // namespace

void Simulation::resizeContactArrays() {
  const std::size_t pairs = m_list.pairCount(), n = m_particles.size();
  // "Touched at the last evaluation" is unknown after a rebuild or restore: 1 makes the next
  // evaluation clear any history that is left.
  m_pair_contact.assign(pairs, Touched::Yes);
  m_pair_rolling_capacity.assign(pairs, 0.0);
  m_acc.assign(n, Accumulator{});  // phase 1 leaves every sum zero again after using it
  m_rolling_state.assign(n, RollingState{});
  m_inv_rolling_capacity.assign(n, 0.0);
  m_rolling_acc.assign(n, Vec3::Zero());  // the sweep leaves every sum zero again
  m_wall_rolling_capacity.assign(n * m_walls.size(), 0.0);
  m_wall_contacts.assign(n, ~0u);
  const auto& row = m_list.rowStart();
  m_pair_row.resize(pairs);
  for (std::size_t i = 0; i < n; ++i)
    std::fill(m_pair_row.begin() + static_cast<std::ptrdiff_t>(row[i]),
              m_pair_row.begin() + static_cast<std::ptrdiff_t>(row[i + 1]), static_cast<ParticleIndex>(i));
  const int chunks = m_pool.threads();
  m_touching.resize(static_cast<std::size_t>(chunks));
  m_touching_count.assign(static_cast<std::size_t>(chunks), 0);
  for (int t = 0; t < chunks; ++t)
    m_touching[static_cast<std::size_t>(t)].resize(row[ThreadPool::chunkBegin(n, chunks, t + 1)] -
                                                   row[ThreadPool::chunkBegin(n, chunks, t)]);
  indexChunkCrossings();
  findWallCandidates();
}

void Simulation::findWallCandidates() {
  // Within the skin of a wall at the list's reference positions. A particle moves at most half a
  // skin before the list is rebuilt, so one that is not a candidate cannot reach a wall that
  // stays where it was at the build; walls that move are tested by every particle.
  const std::size_t n = m_particles.size(), nw = m_walls.size();
  const double skin = m_config.skin_m;
  const auto &rx = m_list.refX(), &ry = m_list.refY(), &rz = m_list.refZ();
  m_wall_candidates.assign(n, 0u);
  m_wall_ref_points.resize(nw);
  for (std::size_t w = 0; w < nw; ++w) {
    const Wall& wall = m_walls[w];
    m_wall_ref_points[w] = wall.point_m;
    for (std::size_t i = 0; i < n; ++i) {
      const double gap = (Vec3(rx[i], ry[i], rz[i]) - wall.point_m).dot(wall.normal) - m_particles.radius[i];
      if (gap < skin) m_wall_candidates[i] |= 1u << w;
    }
  }
}

void Simulation::indexChunkCrossings() {
  const std::size_t n = m_particles.size();
  const int chunks = m_pool.threads();
  const auto& row = m_list.rowStart();
  const auto& nbr = m_list.neighbours();
  m_cross_pair.clear();
  m_cross_start.assign(static_cast<std::size_t>(chunks) + 1, 0);
  for (int t = 0; t < chunks; ++t) {
    const std::size_t b = ThreadPool::chunkBegin(n, chunks, t), e = ThreadPool::chunkBegin(n, chunks, t + 1);
    for (std::size_t i = b; i < e; ++i)
      for (PairIndex k = row[i]; k < row[i + 1]; ++k)
        if (nbr[k] >= e) m_cross_pair.push_back(k);
    m_cross_start[static_cast<std::size_t>(t) + 1] = m_cross_pair.size();
  }
  // Into each chunk, by (j, row): the order in which one thread would have added them.
  m_incoming.resize(m_cross_pair.size());
  for (std::size_t c = 0; c < m_incoming.size(); ++c) m_incoming[c] = static_cast<std::uint32_t>(c);
  std::sort(m_incoming.begin(), m_incoming.end(), [&](std::uint32_t a, std::uint32_t b) {
    const ParticleIndex ja = nbr[m_cross_pair[a]], jb = nbr[m_cross_pair[b]];
    return ja != jb ? ja < jb : a < b;
  });
  m_incoming_start.assign(static_cast<std::size_t>(chunks) + 1, 0);
  std::size_t q = 0;
  for (int t = 0; t < chunks; ++t) {
    const std::size_t e = ThreadPool::chunkBegin(n, chunks, t + 1);
    while (q < m_incoming.size() && nbr[m_cross_pair[m_incoming[q]]] < e) ++q;
    m_incoming_start[static_cast<std::size_t>(t) + 1] = q;
  }
  m_cross_result.resize(m_cross_pair.size());
  m_cross_rolling.resize(m_cross_pair.size());
}

/// One force evaluation: the contact laws and the phases that run them, compiled once for the
/// paper's law (kPaper: every switch read through lawOf<true>, a constant) and once for any law.
/// What the phases share lives here instead of in one long function's locals.
template <bool kPaper>
class Simulation::ForcePass {
 public:
  ForcePass(Simulation& sim, bool update_history, bool close_step);
  /// Phase 0 (the crossing pairs), phase 1 (every row), the rolling sweep, then the checks.
  void run();

 private:
  struct FrameCandidate {
    std::uint32_t part;
    frame::FrameTouch touch;
  };

  void separate(PairIndex k);
  double separation(std::size_t i, ParticleIndex j, double d[3]) const;
  void gather(contact::PairBatch& b, std::size_t q, std::size_t i, ParticleIndex j, PairIndex k) const;
  void evaluate(contact::PairBatch& b) const;
  void store(const contact::PairBatch& b, std::size_t q, std::size_t i, ParticleIndex j, PairIndex k,
             OverlapViolation& bad);
  void crossingBatch(contact::PairBatch& b, const std::size_t* slots, OverlapViolation& bad);
  double surfaceLaw(std::size_t i, const Vec3& normal, double overlap, double reduced_radius,
                    const Vec3& surface_velocity, MaterialIndex surface_material, Vec3& history, Vec3& f, Vec3& tq,
                    double& capacity) const;
  void addWalls(std::size_t i, std::uint32_t walls, Vec3& f, Vec3& tq, double& capacity, OverlapViolation& bad);
  std::size_t frameTouches(std::size_t i, FrameCandidate (&found)[16]) const;
  void addFrame(std::size_t i, Vec3& f, Vec3& tq, double& capacity, OverlapViolation& bad);
  void crossingPairs(int t);
  void ownRows(std::size_t b, std::size_t e, int t);
  std::size_t blockPairs(std::size_t i0, std::size_t i1, std::size_t e, PairIndex* touching, std::size_t count,
                         contact::PairBatch& batch, OverlapViolation& bad);
  void closeRows(std::size_t i0, std::size_t i1, std::size_t e, std::size_t& cross, int t, OverlapViolation& bad);
  void closeRow(std::size_t i, std::size_t e, std::size_t& cross, std::size_t cross_end, std::uint32_t walls,
                bool framed, OverlapViolation& bad);
  void reportViolations() const;
  // The rolling sweep (RollingCdt.hpp), after phase 1: every contact's rolling torque from the
  // spins the particles would reach this step under all their other torques, in the same order
  // and chunking as the forces. The switches are read through lawOf<kPaper>, as in the laws.
  void rollingCrossings(int t);
  void rollingRows(std::size_t b, std::size_t e, int t);
  void closeSteps(std::size_t b, std::size_t e, int t);
  bool guarded() const { return contact::lawOf<kPaper>(configured).rolling_guard; }
  bool twists() const { return contact::lawOf<kPaper>(configured).rolling_resists_twist; }
  Vec3 spin(std::size_t i) const { return Vec3(p.wx[i], p.wy[i], p.wz[i]); }
  Vec3 rolledPart(const Vec3& w, const Vec3& normal) const;
  Vec3 pairNormal(std::size_t i, ParticleIndex j) const;
  Vec3 pairTorque(double cap, std::size_t i, ParticleIndex j) const;
  Vec3 surfaceTorque(double cap, const Vec3& normal, std::size_t i, double inv_capacity) const;

  Simulation& s;
  ParticleStore& p;
  const bool update_history, close_step;
  const std::size_t n;
  const double dt;
  // Read inside the laws through lawOf<kPaper>, so that the paper's law tests no switch.
  const contact::ModelSwitches& configured;
  const double frac;
  const bool per[3];
  const double len[3];
  const std::vector<PairIndex>& row;
  const std::vector<ParticleIndex>& nbr;
  std::vector<Vec3>& hist;
  const std::size_t nw;
  const bool rolling;
  const bool has_frame;
  const double same_contact_cos = std::cos(30.0 * kPi / 180.0);
  std::vector<OverlapViolation> violation;
  const std::uint32_t all_walls;
  std::uint32_t moved_walls = 0;  // walls away from where they were at the list's build
};

template <bool kPaper>
Simulation::ForcePass<kPaper>::ForcePass(Simulation& sim, bool update_history_, bool close_step_)
    : s(sim),
      p(sim.m_particles),
      update_history(update_history_),
      close_step(close_step_),
      n(p.size()),
      dt(sim.m_config.dt_s),
      configured(sim.m_config.model),
      frac(sim.m_config.max_overlap_fraction),
      per{sim.m_config.box.periodic(0), sim.m_config.box.periodic(1), sim.m_config.box.periodic(2)},
      len{sim.m_config.box.length(0), sim.m_config.box.length(1), sim.m_config.box.length(2)},
      row(sim.m_list.rowStart()),
      nbr(sim.m_list.neighbours()),
      hist(sim.m_contacts.pairs()),
      nw(sim.m_walls.size()),
      rolling(sim.m_any_rolling_friction),
      has_frame(sim.m_frame != nullptr),
      violation(static_cast<std::size_t>(sim.m_pool.threads())),
      all_walls(nw == 32 ? ~0u : (1u << nw) - 1u) {
  s.m_nonfinite.assign(static_cast<std::size_t>(s.m_pool.threads()), n);
  for (std::size_t w = 0; w < nw; ++w)
    if (s.m_walls[w].point_m != s.m_wall_ref_points[w]) moved_walls |= 1u << w;
}

// Pair k = (i, j) stops touching: its history can only be non-zero if it touched at the last
// evaluation.
template <bool kPaper>
__attribute__((always_inline)) inline void Simulation::ForcePass<kPaper>::separate(PairIndex k) {
  s.m_pair_rolling_capacity[k] = 0.0;
  if (update_history) {
    hist[k].setZero();
    s.m_pair_contact[k] = Touched::No;
  }  // else the flag is kept: the history is still to clear
}

// x_i - x_j (minimum image) and its square.
template <bool kPaper>
__attribute__((always_inline)) inline double Simulation::ForcePass<kPaper>::separation(std::size_t i, ParticleIndex j,
                                                                                       double d[3]) const {
  d[0] = p.x[i] - p.x[j];
  d[1] = p.y[i] - p.y[j];
  d[2] = p.z[i] - p.z[j];
  for (int a = 0; a < 3; ++a)
    if (per[a]) d[a] = minimumImage(d[a], len[a]);
  return d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
}

// Touching pair k = (i, j) into slot q of a batch. Every phase evaluates its pairs through
// these batches (PairBatch.hpp), so a pair's result does not depend on which phase did.
template <bool kPaper>
__attribute__((always_inline)) inline void Simulation::ForcePass<kPaper>::gather(contact::PairBatch& b, std::size_t q,
                                                                                 std::size_t i, ParticleIndex j,
                                                                                 PairIndex k) const {
  double d[3];
  separation(i, j, d);
  b.dx[q] = d[0];
  b.dy[q] = d[1];
  b.dz[q] = d[2];
  b.ri[q] = p.radius[i];
  b.rj[q] = p.radius[j];
  b.mi[q] = p.mass[i];
  b.mj[q] = p.mass[j];
  b.dvx[q] = p.vx[i] - p.vx[j];
  b.dvy[q] = p.vy[i] - p.vy[j];
  b.dvz[q] = p.vz[i] - p.vz[j];
  b.wix[q] = p.wx[i];
  b.wiy[q] = p.wy[i];
  b.wiz[q] = p.wz[i];
  b.wjx[q] = p.wx[j];
  b.wjy[q] = p.wy[j];
  b.wjz[q] = p.wz[j];
  b.setProperties(q, s.m_pair_table(p.material[i], p.material[j]));
  const Vec3& h = hist[k];
  b.hx[q] = h.x();
  b.hy[q] = h.y();
  b.hz[q] = h.z();
}

template <bool kPaper>
inline void Simulation::ForcePass<kPaper>::evaluate(contact::PairBatch& b) const {
  contact::evaluatePairs(contact::lawOf<kPaper>(configured), kPaper, dt, b);
}

// Slot q's outcome back to pair k = (i, j): its history, rolling capacity and flag.
template <bool kPaper>
__attribute__((always_inline)) inline void Simulation::ForcePass<kPaper>::store(const contact::PairBatch& b,
                                                                                std::size_t q, std::size_t i,
                                                                                ParticleIndex j, PairIndex k,
                                                                                OverlapViolation& bad) {
  const double r_min = std::min(b.ri[q], b.rj[q]);
  if (b.overlap[q] > frac * r_min) bad.record(static_cast<ParticleIndex>(i), j, b.overlap[q], r_min);
  if (update_history) hist[k] = Vec3(b.hx[q], b.hy[q], b.hz[q]);
  s.m_pair_rolling_capacity[k] = b.capacity[q];
  s.m_pair_contact[k] = Touched::Yes;
}

// The law of particle i against a fixed surface (a wall, a part of the frame): infinite mass, no
// spin, moving at surface_velocity. Adds the force, torque and rolling capacity to i's sums and
// returns that capacity, mu_r |F_N| R.
template <bool kPaper>
__attribute__((always_inline)) inline double Simulation::ForcePass<kPaper>::surfaceLaw(
    std::size_t i, const Vec3& normal, double overlap, double reduced_radius, const Vec3& surface_velocity,
    MaterialIndex surface_material, Vec3& history, Vec3& f, Vec3& tq, double& capacity) const {
  contact::ContactPoint c;
  c.normal = normal;
  c.overlap_m = overlap;
  c.reduced_radius_m = reduced_radius;
  c.effective_mass_kg = p.mass[i];
  c.lever_i_m = p.radius[i] - overlap;
  c.lever_j_m = 0.0;
  c.velocity_i = Vec3(p.vx[i], p.vy[i], p.vz[i]);
  c.velocity_j = surface_velocity;
  c.omega_i = Vec3(p.wx[i], p.wy[i], p.wz[i]);
  c.omega_j.setZero();
  const PairProperties& pp = s.m_pair_table(p.material[i], surface_material);
  const auto res = contact::evaluateContact(pp, contact::lawOf<kPaper>(configured), c, dt, history);
  f += res.force_i;
  tq += res.torque_i;
  const double cap = pp.rolling_friction * res.rolling_normal_force_N * reduced_radius;
  capacity += cap;
  return cap;
}

// Particle i against the walls in `walls` (its candidates, those that moved, those it touched),
// added to its sums.
template <bool kPaper>
__attribute__((always_inline)) inline void Simulation::ForcePass<kPaper>::addWalls(std::size_t i, std::uint32_t walls,
                                                                                   Vec3& f, Vec3& tq, double& capacity,
                                                                                   OverlapViolation& bad) {
  const double ri = p.radius[i];
  const Vec3 xi(p.x[i], p.y[i], p.z[i]);
  const std::uint32_t touched_before = s.m_wall_contacts[i];
  std::uint32_t wall_contacts = 0;
  for (std::uint32_t mask = walls; mask != 0; mask &= mask - 1) {
    const std::size_t w = static_cast<std::size_t>(__builtin_ctz(mask));
    const Wall& wall = s.m_walls[w];
    const double overlap = ri - (xi - wall.point_m).dot(wall.normal);
    if (overlap <= 0.0) {
      // The history can only be non-zero if the particle touched this wall last time.
      if (touched_before >> w & 1u) {
        s.m_wall_rolling_capacity[i * nw + w] = 0.0;
        if (update_history) s.m_contacts.wall(i, w).setZero();
        else wall_contacts |= 1u << w;  // bit kept: the history is still to clear
      }
      continue;
    }
    Vec3& wh = s.m_contacts.wall(i, w);
    wall_contacts |= 1u << w;
    if (overlap > frac * ri) bad.record(static_cast<ParticleIndex>(i), n + w, overlap, ri);
    Vec3 h = wh;
    s.m_wall_rolling_capacity[i * nw + w] =
        surfaceLaw(i, wall.normal, overlap, ri, wall.velocity_m_per_s, wall.material, h, f, tq, capacity);
    if (update_history) wh = h;
  }
  s.m_wall_contacts[i] = wall_contacts;
}

// The frame's parts that particle i overlaps, deepest first, among those listed near it at the
// build (struts, then nodes, as the grid gives them, then the plates).
template <bool kPaper>
std::size_t Simulation::ForcePass<kPaper>::frameTouches(std::size_t i, FrameCandidate (&found)[16]) const {
  const frame::Frame& fr = *s.m_frame;
  const Vec3 c(p.x[i], p.y[i], p.z[i]);
  const double ri = p.radius[i];
  std::size_t count = 0;
  const auto strut_count = static_cast<std::uint32_t>(fr.struts.size());
  const auto first_plate = static_cast<std::uint32_t>(fr.struts.size() + fr.nodes.size());
  const bool nodes = contact::lawOf<kPaper>(configured).frame_nodes;
  for (std::uint32_t q = s.m_frame_near_start[i], e = s.m_frame_near_start[i + 1]; q < e; ++q) {
    const std::uint32_t k = s.m_frame_near[q];
    const bool node = k >= strut_count && k < first_plate;
    if (node && !nodes) continue;
    // Without node spheres nothing else closes a strut's ends.
    auto t = k >= first_plate ? frame::touchPlate(fr.plates[k - first_plate], c, ri)
             : node           ? frame::touchNode(fr.nodes[k - strut_count], c, ri)
             : nodes          ? frame::touchStrut(fr.struts[k], c, ri)
                              : frame::touchClosedStrut(fr.struts[k], c, ri);
    if (t && count < 16) found[count++] = {k, *t};
  }
  std::sort(found, found + count, [](const FrameCandidate& a, const FrameCandidate& b) {
    return a.touch.overlap_m != b.touch.overlap_m ? a.touch.overlap_m > b.touch.overlap_m : a.part < b.part;
  });
  return count;
}

// Particle i against the frame: every strut surface and node it overlaps (FrameContact.hpp),
// with the law of walls (infinite mass, no spin) and the Hertz radius of the touch.
//  - Where struts meet, a sphere can overlap a strut and a node (or two struts) at nearly the
//    same point: touches whose normals lie within 30 degrees of a deeper one are the same
//    contact and are dropped, so a joint is as stiff as a plain strut.
//  - A touch keeps the history of the particle's previous touch of the same part or, failing
//    that, of a previous touch within 30 degrees of it: sliding from a strut over a node onto the
//    next strut keeps its tangential spring.
// Not inlined (it is large), and called only with a frame: the call alone would cost a run
// without one on every particle and step (docs/benchmarks.md, "Measured and kept").
template <bool kPaper>
void Simulation::ForcePass<kPaper>::addFrame(std::size_t i, Vec3& f, Vec3& tq, double& capacity,
                                             OverlapViolation& bad) {
  FrameCandidate found[16];
  const std::size_t count = frameTouches(i, found);
  // Most particles touch no part now and touched none before: nothing to do or to store.
  if (count == 0 && s.m_contacts.frame(i)[0].part == kNoFramePart) return;
  const double ri = p.radius[i];
  const FrameSlots before = s.m_contacts.frame(i);
  FrameSlots after{};
  bool inherited[kMaxFrameContacts] = {};
  std::size_t accepted = 0;
  for (std::size_t q = 0; q < count && accepted < kMaxFrameContacts; ++q) {
    const frame::FrameTouch& t = found[q].touch;
    bool same = false;
    for (std::size_t a = 0; a < accepted && !same; ++a) same = t.normal.dot(after[a].normal) > same_contact_cos;
    if (same) continue;
    // History: the same part's, else the closest previous touch within 30 degrees.
    Vec3 h = Vec3::Zero();
    int from = -1;
    for (std::size_t b = 0; b < kMaxFrameContacts; ++b)
      if (before[b].part == found[q].part) from = static_cast<int>(b);
    if (from < 0) {
      double best = same_contact_cos;
      for (std::size_t b = 0; b < kMaxFrameContacts; ++b)
        if (before[b].part != kNoFramePart && !inherited[b] && before[b].normal.dot(t.normal) > best) {
          best = before[b].normal.dot(t.normal);
          from = static_cast<int>(b);
        }
    }
    if (from >= 0) {
      h = before[static_cast<std::size_t>(from)].history;
      inherited[from] = true;
    }
    if (t.overlap_m > frac * ri) bad.record(static_cast<ParticleIndex>(i), n + nw + found[q].part, t.overlap_m, ri);
    const Vec3 h_before = h;
    FrameContactSlot& slot = after[accepted++];
    const bool sphere_radius =
        contact::lawOf<kPaper>(configured).frame_contact_radius == contact::ModelSwitches::FrameContactRadius::Sphere;
    const double radius = sphere_radius ? ri : t.reduced_radius_m;
    slot.rolling_capacity =
        surfaceLaw(i, t.normal, t.overlap_m, radius, Vec3::Zero(), s.m_frame_material, h, f, tq, capacity);
    slot.part = found[q].part;
    slot.normal = t.normal;
    slot.history = update_history ? h : h_before;
  }
  s.m_contacts.frame(i) = after;
}

// Phase 0: the crossing pairs of chunk t, into their buffer (the owner of each row adds them).
template <bool kPaper>
void Simulation::ForcePass<kPaper>::crossingPairs(int t) {
  OverlapViolation& bad = violation[static_cast<std::size_t>(t)];
  contact::PairBatch batch;
  std::size_t slots[contact::kPairBatch];  // the crossing pair of each of the batch's slots
  double d[3];
  for (std::size_t c = s.m_cross_start[static_cast<std::size_t>(t)];
       c < s.m_cross_start[static_cast<std::size_t>(t) + 1]; ++c) {
    const PairIndex k = s.m_cross_pair[c];
    const std::size_t i = s.m_pair_row[k];
    const ParticleIndex j = nbr[k];
    const double d2 = separation(i, j, d);
    const double sum_r = p.radius[i] + p.radius[j];
    CrossResult& r = s.m_cross_result[c];
    r.contact = d2 < sum_r * sum_r;
    if (!r.contact) {
      if (s.m_pair_contact[k] == Touched::Yes) separate(k);
      continue;
    }
    slots[batch.size] = c;
    gather(batch, batch.size++, i, j, k);
    if (batch.size == contact::kPairBatch) crossingBatch(batch, slots, bad);
  }
  if (batch.size > 0) crossingBatch(batch, slots, bad);
}

// Evaluates a batch of crossing pairs into their buffer and empties it.
template <bool kPaper>
void Simulation::ForcePass<kPaper>::crossingBatch(contact::PairBatch& b, const std::size_t* slots,
                                                  OverlapViolation& bad) {
  evaluate(b);
  for (std::size_t q = 0; q < b.size; ++q) {
    const std::size_t c = slots[q];
    const PairIndex k = s.m_cross_pair[c];
    store(b, q, s.m_pair_row[k], nbr[k], k, bad);
    CrossResult& r = s.m_cross_result[c];
    r.force_i = Vec3(b.fx[q], b.fy[q], b.fz[q]);
    r.torque_i = Vec3(b.tix[q], b.tiy[q], b.tiz[q]);
    r.torque_j = Vec3(b.tjx[q], b.tjy[q], b.tjz[q]);
    r.capacity = b.capacity[q];
  }
  b.size = 0;
}

// Phase 1 for chunk [b, e), a block of rows at a time: (1) the touching pairs of the block are
// listed without a branch (touching or not is unpredictable from one pair to the next, and a
// mispredicted branch also stops the square roots of consecutive pairs from overlapping in the
// pipeline); (2) their laws run in pair order, both sides added to the particles' sums as they
// go; (3) the rows are closed: crossing pairs, walls, the closing half kick. The sums see the
// same additions in the same order as a single thread going row by row.
template <bool kPaper>
void Simulation::ForcePass<kPaper>::ownRows(std::size_t b, std::size_t e, int t) {
  OverlapViolation& bad = violation[static_cast<std::size_t>(t)];
  for (std::size_t q = s.m_incoming_start[static_cast<std::size_t>(t)];
       q < s.m_incoming_start[static_cast<std::size_t>(t) + 1]; ++q) {
    const std::uint32_t c = s.m_incoming[q];
    const CrossResult& r = s.m_cross_result[c];
    if (!r.contact) continue;
    Accumulator& a = s.m_acc[nbr[s.m_cross_pair[c]]];
    a.force -= r.force_i;
    a.torque += r.torque_j;
    a.capacity += r.capacity;
  }
  PairIndex* const touching = s.m_touching[static_cast<std::size_t>(t)].data();
  std::size_t touching_count = 0;
  std::size_t cross = s.m_cross_start[static_cast<std::size_t>(t)];
  contact::PairBatch batch;
  for (std::size_t i0 = b; i0 < e;) {
    std::size_t i1 = i0 + 1;
    while (i1 < e && row[i1 + 1] - row[i0] <= kBlockPairs) ++i1;
    touching_count = blockPairs(i0, i1, e, touching, touching_count, batch, bad);
    closeRows(i0, i1, e, cross, t, bad);
    i0 = i1;
  }
  s.m_touching_count[static_cast<std::size_t>(t)] = touching_count;
  if (close_step && !rolling) closeSteps(b, e, t);  // else after the rolling sweep
}

// Steps (1) and (2) of phase 1 for rows [i0, i1): lists their touching pairs after the `count`
// already in `touching` and runs their laws, a batch at a time; returns the new count.
template <bool kPaper>
__attribute__((always_inline)) inline std::size_t Simulation::ForcePass<kPaper>::blockPairs(
    std::size_t i0, std::size_t i1, std::size_t e, PairIndex* touching, std::size_t count, contact::PairBatch& batch,
    OverlapViolation& bad) {
  double d[3];
  const std::size_t block_first = count;
  for (PairIndex k = row[i0]; k < row[i1]; ++k) {
    const ParticleIndex j = nbr[k];
    const double d2 = separation(s.m_pair_row[k], j, d);
    const double sum_r = p.radius[s.m_pair_row[k]] + p.radius[j];
    const bool in_chunk = j < e;  // crossing pairs belong to phase 0
    const bool touches = d2 < sum_r * sum_r;
    // & rather than &&: short-circuited, the test branched on `touches` itself, which is
    // unpredictable; the stale flag is rare and its branch predicted.
    const bool stale = !touches & in_chunk & (s.m_pair_contact[k] == Touched::Yes);
    if (stale) separate(k);
    touching[count] = k;
    count += touches & in_chunk;
  }
  for (std::size_t q0 = block_first; q0 < count; q0 += contact::kPairBatch) {
    batch.size = std::min(count - q0, contact::kPairBatch);
    for (std::size_t q = 0; q < batch.size; ++q) {
      const PairIndex k = touching[q0 + q];
      gather(batch, q, s.m_pair_row[k], nbr[k], k);
      // Asked for now, written after the batch's laws: waiting on the j side's sums was a
      // quarter of the bed's pair rows (docs/benchmarks.md, "The j side's sums, prefetched").
      __builtin_prefetch(&s.m_acc[nbr[k]], 1, 3);
    }
    evaluate(batch);
    for (std::size_t q = 0; q < batch.size; ++q) {
      const PairIndex k = touching[q0 + q];
      const std::size_t i = s.m_pair_row[k];
      const ParticleIndex j = nbr[k];
      store(batch, q, i, j, k, bad);
      Accumulator& ai = s.m_acc[i];
      ai.force += Vec3(batch.fx[q], batch.fy[q], batch.fz[q]);
      ai.torque += Vec3(batch.tix[q], batch.tiy[q], batch.tiz[q]);
      ai.capacity += batch.capacity[q];
      Accumulator& aj = s.m_acc[j];
      aj.force -= Vec3(batch.fx[q], batch.fy[q], batch.fz[q]);
      aj.torque += Vec3(batch.tjx[q], batch.tjy[q], batch.tjz[q]);
      aj.capacity += batch.capacity[q];
    }
  }
  return count;
}

// Step (3) of phase 1 for rows [i0, i1): their pair sums out to the force and torque arrays in
// one plain pass (the accumulators zeroed for the next evaluation, while in cache); then the rows
// that have any get their crossing pairs, walls and frame added, in that order (closeRow); then
// the rolling sweep's inputs. The closing half kicks follow the chunk's last sweep. Apart, a free
// particle (most of a pour's) costs a few instructions of plain passes, not a whole closing.
template <bool kPaper>
__attribute__((always_inline)) inline void Simulation::ForcePass<kPaper>::closeRows(std::size_t i0, std::size_t i1,
                                                                                    std::size_t e, std::size_t& cross,
                                                                                    int t, OverlapViolation& bad) {
  double *const fx = p.fx.data(), *const fy = p.fy.data(), *const fz = p.fz.data();
  double *const tx = p.tx.data(), *const ty = p.ty.data(), *const tz = p.tz.data();
  double* const capacity = s.m_inv_rolling_capacity.data();  // the summed capacity until the last pass
  Accumulator* const acc = s.m_acc.data();
  for (std::size_t i = i0; i < i1; ++i) {
    fx[i] = acc[i].force.x();
    fy[i] = acc[i].force.y();
    fz[i] = acc[i].force.z();
    tx[i] = acc[i].torque.x();
    ty[i] = acc[i].torque.y();
    tz[i] = acc[i].torque.z();
    capacity[i] = acc[i].capacity;
    acc[i] = Accumulator{};
  }
  // Once the chunk's crossing pairs are used up (from the start with one thread), no row is read.
  const std::size_t cross_end = s.m_cross_start[static_cast<std::size_t>(t) + 1];
  for (std::size_t i = i0; i < i1; ++i) {
    const bool crosses = cross < cross_end && row[i + 1] > row[i] && nbr[row[i + 1] - 1] >= e;
    const std::uint32_t walls = s.m_wall_candidates[i] | moved_walls | (s.m_wall_contacts[i] & all_walls);
    if (walls == 0) s.m_wall_contacts[i] = 0;  // else addWalls sets it (all ones after a rebuild: unknown)
    // A frame contact needs a part listed near the particle, or one it touched (to forget it).
    const bool framed = has_frame && (s.m_frame_near_start[i + 1] > s.m_frame_near_start[i] ||
                                      s.m_contacts.frame(i)[0].part != kNoFramePart);
    if (crosses || walls != 0 || framed) closeRow(i, e, cross, cross_end, walls, framed, bad);
  }
  if (!rolling) return;
  for (std::size_t i = i0; i < i1; ++i) {
    // The rolling sweep reads these only for particles with a rolling contact.
    const double c = capacity[i];
    capacity[i] = c > 0.0 ? 1.0 / c : 0.0;
    if (c > 0.0) {
      RollingState& rs = s.m_rolling_state[i];
      rs.inv_inertia = p.inv_inertia[i];
      rs.predicted_omega = Vec3(p.wx[i], p.wy[i], p.wz[i]) + (dt * rs.inv_inertia) * Vec3(tx[i], ty[i], tz[i]);
    }
  }
}

// Row i's crossing pairs (`cross` walks the chunk's up to cross_end; rows are sorted by j, so they
// close it), walls (those in `walls`) and frame (if `framed`), added to its force, torque and
// summed capacity.
template <bool kPaper>
void Simulation::ForcePass<kPaper>::closeRow(std::size_t i, std::size_t e, std::size_t& cross, std::size_t cross_end,
                                             std::uint32_t walls, bool framed, OverlapViolation& bad) {
  Vec3 f(p.fx[i], p.fy[i], p.fz[i]), tq(p.tx[i], p.ty[i], p.tz[i]);
  double capacity = s.m_inv_rolling_capacity[i];
  for (PairIndex k = row[i + 1]; cross < cross_end && k > row[i] && nbr[k - 1] >= e; --k, ++cross) {
    const CrossResult& r = s.m_cross_result[cross];
    if (!r.contact) continue;
    f += r.force_i;
    tq += r.torque_i;
    capacity += r.capacity;
  }
  if (walls != 0) addWalls(i, walls, f, tq, capacity, bad);
  if (framed) addFrame(i, f, tq, capacity, bad);
  p.fx[i] = f.x();
  p.fy[i] = f.y();
  p.fz[i] = f.z();
  p.tx[i] = tq.x();
  p.ty[i] = tq.y();
  p.tz[i] = tq.z();
  s.m_inv_rolling_capacity[i] = capacity;
}

// The part of a relative spin that a rolling torque opposes: all of it, or without the twisting
// resistance (LIGGGHTS) its part in the tangent plane.
template <bool kPaper>
__attribute__((always_inline)) inline Vec3 Simulation::ForcePass<kPaper>::rolledPart(const Vec3& w,
                                                                                     const Vec3& normal) const {
  return twists() ? w : Vec3(w - w.dot(normal) * normal);
}

template <bool kPaper>
Vec3 Simulation::ForcePass<kPaper>::pairNormal(std::size_t i, ParticleIndex j) const {
  double d[3];
  separation(i, j, d);
  return Vec3(d[0], d[1], d[2]).normalized();
}

// The rolling torque of pair (i, j) of capacity cap: its share of the stopping torque, against
// the predicted relative spin with the guard (RollingCdt.hpp), the present one without it.
template <bool kPaper>
__attribute__((always_inline)) inline Vec3 Simulation::ForcePass<kPaper>::pairTorque(double cap, std::size_t i,
                                                                                     ParticleIndex j) const {
  const RollingState& si = s.m_rolling_state[i];
  const RollingState& sj = s.m_rolling_state[j];
  Vec3 w = guarded() ? Vec3(si.predicted_omega - sj.predicted_omega) : Vec3(spin(i) - spin(j));
  if (!twists()) w = rolledPart(w, pairNormal(i, j));
  if (!guarded()) return contact::rollingTorqueCdt(cap, w, contact::kNoGuard);
  const double share = cap * std::min(s.m_inv_rolling_capacity[i], s.m_inv_rolling_capacity[j]);
  const double stop_gain = share / ((si.inv_inertia + sj.inv_inertia) * dt);
  return contact::rollingTorqueCdt(cap, w, stop_gain);
}

// A fixed surface's rolling torque on i: its share of the stopping torque, from i's spin alone.
template <bool kPaper>
__attribute__((always_inline)) inline Vec3 Simulation::ForcePass<kPaper>::surfaceTorque(double cap, const Vec3& normal,
                                                                                        std::size_t i,
                                                                                        double inv_capacity) const {
  const RollingState& si = s.m_rolling_state[i];
  const Vec3 w = rolledPart(guarded() ? si.predicted_omega : spin(i), normal);
  return contact::rollingTorqueCdt(cap, w, guarded() ? cap * inv_capacity / (si.inv_inertia * dt) : contact::kNoGuard);
}

// The rolling sweep's phase 0: the crossing pairs of chunk t, into their buffer.
template <bool kPaper>
void Simulation::ForcePass<kPaper>::rollingCrossings(int t) {
  for (std::size_t c = s.m_cross_start[static_cast<std::size_t>(t)];
       c < s.m_cross_start[static_cast<std::size_t>(t) + 1]; ++c) {
    const PairIndex k = s.m_cross_pair[c];
    const double cap = s.m_pair_rolling_capacity[k];
    if (cap > 0.0) s.m_cross_rolling[c] = pairTorque(cap, s.m_pair_row[k], nbr[k]);
  }
}

// The rolling sweep's phase 1 for chunk [b, e): the touching pairs of phase 1 in pair order,
// then each row closed (its crossing pairs, walls and frame, the closing half kick).
template <bool kPaper>
void Simulation::ForcePass<kPaper>::rollingRows(std::size_t b, std::size_t e, int t) {
  for (std::size_t q = s.m_incoming_start[static_cast<std::size_t>(t)];
       q < s.m_incoming_start[static_cast<std::size_t>(t) + 1]; ++q) {
    const std::uint32_t c = s.m_incoming[q];
    const PairIndex k = s.m_cross_pair[c];
    if (s.m_pair_rolling_capacity[k] > 0.0) s.m_rolling_acc[nbr[k]] -= s.m_cross_rolling[c];
  }
  const PairIndex* const touching = s.m_touching[static_cast<std::size_t>(t)].data();
  const std::size_t touching_count = s.m_touching_count[static_cast<std::size_t>(t)];
  for (std::size_t q = 0; q < touching_count; ++q) {
    const PairIndex k = touching[q];
    const double cap = s.m_pair_rolling_capacity[k];
    if (cap == 0.0) continue;  // mu_r = 0, or F_N = 0
    const std::size_t i = s.m_pair_row[k];
    const ParticleIndex j = nbr[k];
    const Vec3 mk = pairTorque(cap, i, j);
    s.m_rolling_acc[i] += mk;
    s.m_rolling_acc[j] -= mk;
  }
  std::size_t cross = s.m_cross_start[static_cast<std::size_t>(t)];
  const std::size_t cross_end = s.m_cross_start[static_cast<std::size_t>(t) + 1];
  for (std::size_t i = b; i < e; ++i) {
    const double inv_capacity = s.m_inv_rolling_capacity[i];
    if (inv_capacity == 0.0) {  // no contact with rolling friction: no rolling torque to add
      for (PairIndex k = row[i + 1]; cross < cross_end && k > row[i] && nbr[k - 1] >= e; --k) ++cross;
      continue;
    }
    Vec3 m = s.m_rolling_acc[i];
    s.m_rolling_acc[i].setZero();  // zero for the next sweep
    for (PairIndex k = row[i + 1]; cross < cross_end && k > row[i] && nbr[k - 1] >= e; --k, ++cross)
      if (s.m_pair_rolling_capacity[s.m_cross_pair[cross]] > 0.0) m += s.m_cross_rolling[cross];
    for (std::uint32_t mask = s.m_wall_contacts[i]; mask != 0; mask &= mask - 1) {
      const std::size_t w = static_cast<std::size_t>(__builtin_ctz(mask));
      const double cap = s.m_wall_rolling_capacity[i * nw + w];
      if (cap != 0.0) m += surfaceTorque(cap, s.m_walls[w].normal, i, inv_capacity);
    }
    if (has_frame)
      for (const FrameContactSlot& slot : s.m_contacts.frame(i))
        if (slot.part != kNoFramePart && slot.rolling_capacity != 0.0)
          m += surfaceTorque(slot.rolling_capacity, slot.normal, i, inv_capacity);
    p.tx[i] += m.x();
    p.ty[i] += m.y();
    p.tz[i] += m.z();
  }
  if (close_step) closeSteps(b, e, t);
}

// The closing half kick of chunk [b, e), once its last sweep is done: no other chunk reads its
// velocities after phase 0 (crossing pairs are evaluated there).
template <bool kPaper>
void Simulation::ForcePass<kPaper>::closeSteps(std::size_t b, std::size_t e, int t) {
  const std::size_t bad = kickRange(p, s.m_config.gravity_m_per_s2, 0.5 * dt, b, e);
  if (bad != e) s.m_nonfinite[static_cast<std::size_t>(t)] = bad;
}

template <bool kPaper>
void Simulation::ForcePass<kPaper>::run() {
  if (s.m_pool.threads() > 1) s.m_pool.parallelFor(n, [this](std::size_t, std::size_t, int t) { crossingPairs(t); });
  s.m_pool.parallelFor(n, [this](std::size_t b, std::size_t e, int t) { ownRows(b, e, t); });
  if (rolling) {
    if (s.m_pool.threads() > 1)
      s.m_pool.parallelFor(n, [this](std::size_t, std::size_t, int t) { rollingCrossings(t); });
    s.m_pool.parallelFor(n, [this](std::size_t b, std::size_t e, int t) { rollingRows(b, e, t); });
  }
  reportViolations();
  for (std::size_t b : s.m_nonfinite)
    if (b != n) s.reportNonFinite(b);
}

// The first offending contact of all threads' (the smallest key), as a blow-up or a bad
// initial state.
template <bool kPaper>
void Simulation::ForcePass<kPaper>::reportViolations() const {
  const OverlapViolation* worst = nullptr;
  for (const auto& v : violation)
    if (v.found && (!worst || v.i < worst->i || (v.i == worst->i && v.other < worst->other))) worst = &v;
  if (!worst) return;
  std::ostringstream os;
  // Before the first step nothing has moved: the state was placed so, the time step is innocent.
  const bool initial = s.m_step == 0;
  if (initial) os << "bad initial state: particle id " << p.id[worst->i] << " overlaps ";
  else
    os << "blow-up at step " << s.m_step << " (t = " << s.m_time_s << " s): particle id " << p.id[worst->i]
       << " overlaps ";
  const std::size_t other = worst->other;
  if (other < n) os << "particle id " << p.id[other];
  else if (other < n + nw) os << "wall '" << s.m_walls[other - n].name << "'";
  else if (other - n - nw < s.m_frame->struts.size()) os << "frame strut " << other - n - nw;
  else if (other - n - nw - s.m_frame->struts.size() < s.m_frame->nodes.size())
    os << "frame node " << other - n - nw - s.m_frame->struts.size();
  else os << "the orifice plate";
  os << " by " << worst->overlap_m << " m, " << 100.0 * worst->overlap_m / worst->radius_m << "% of its radius (limit "
     << 100.0 * frac << "%)";
  if (initial) {
    os << "; particles were placed overlapping, at one point, or through a wall";
    throw InitialStateError(os.str());
  }
  os << "; likely cause: the time step dt = " << dt << " s is too large for the impact speeds";
  throw BlowUpError(os.str());
}

void Simulation::computeForces(bool update_history, bool close_step) {
  if (m_config.model == contact::kPaperLaw) ForcePass<true>(*this, update_history, close_step).run();
  else ForcePass<false>(*this, update_history, close_step).run();
}

}  // namespace poreflow::engine
