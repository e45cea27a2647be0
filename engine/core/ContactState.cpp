#include "engine/core/ContactState.hpp"

#include <algorithm>

namespace poreflow::engine {

namespace {

template <class T>
void permuteBlocks(std::vector<T>& a, const std::vector<ParticleIndex>& order, std::size_t per_particle) {
  std::vector<T> out(a.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    std::copy_n(a.begin() + static_cast<std::ptrdiff_t>(order[k] * per_particle), per_particle,
                out.begin() + static_cast<std::ptrdiff_t>(k * per_particle));
  a.swap(out);
}

template <class T>
void compactBlocks(std::vector<T>& a, const std::vector<char>& keep, std::size_t per_particle) {
  std::size_t out = 0;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) {
      std::copy_n(a.begin() + static_cast<std::ptrdiff_t>(i * per_particle), per_particle,
                  a.begin() + static_cast<std::ptrdiff_t>(out * per_particle));
      ++out;
    }
  a.resize(out * per_particle);
}

}  // namespace

void ContactState::addParticle() {
  ++m_particles;
  m_wall.resize(m_particles * m_walls, Vec3::Zero());
  if (m_has_frame) m_frame.emplace_back();
}

void ContactState::permute(const std::vector<ParticleIndex>& order) {
  permuteBlocks(m_wall, order, m_walls);
  if (m_has_frame) permuteBlocks(m_frame, order, 1);
}

void ContactState::compact(const std::vector<char>& keep) {
  compactBlocks(m_wall, keep, m_walls);
  if (m_has_frame) compactBlocks(m_frame, keep, 1);
  m_particles = static_cast<std::size_t>(std::count_if(keep.begin(), keep.end(), [](char k) { return k != 0; }));
}

void ContactState::setFrame(bool present) {
  m_has_frame = present;
  m_frame.assign(present ? m_particles : 0, FrameSlots{});
}

int ContactState::frameContactCount(std::size_t i) const {
  int count = 0;
  if (m_has_frame)
    for (const auto& slot : m_frame[i]) count += slot.part != kNoFramePart;
  return count;
}

std::vector<HistoryEntry> ContactState::keyedPairs(const NeighbourList& list,
                                                   const std::vector<ParticleId>& ids) const {
  if (!m_attached) return m_keyed;
  std::vector<HistoryEntry> keyed;
  const auto& row = list.rowStart();
  const auto& nbr = list.neighbours();
  for (std::size_t i = 0; i < list.particleCount(); ++i)
    for (PairIndex k = row[i]; k < row[i + 1]; ++k) {
      const Vec3& h = m_pair[k];
      if (h.x() == 0.0 && h.y() == 0.0 && h.z() == 0.0) continue;
      const ParticleId a = ids[i], b = ids[nbr[k]];
      keyed.push_back({pairKey(a, b), a < b ? h : Vec3(-h)});
    }
  std::sort(keyed.begin(), keyed.end(), [](const HistoryEntry& l, const HistoryEntry& r) { return l.key < r.key; });
  return keyed;
}

ContactState ContactState::detached(const NeighbourList& list, const std::vector<ParticleId>& ids) const {
  ContactState copy = *this;
  copy.detachPairs(list, ids);
  return copy;
}

void ContactState::detachPairs(const NeighbourList& list, const std::vector<ParticleId>& ids) {
  if (!m_attached) return;
  m_keyed = keyedPairs(list, ids);
  m_pair.clear();
  m_attached = false;
}

void ContactState::attachPairs(const NeighbourList& list, const std::vector<ParticleId>& ids) {
  m_pair.assign(list.pairCount(), Vec3::Zero());
  const auto& row = list.rowStart();
  const auto& nbr = list.neighbours();
  if (!m_keyed.empty())
    for (std::size_t i = 0; i < list.particleCount(); ++i)
      for (PairIndex k = row[i]; k < row[i + 1]; ++k) {
        const ParticleId a = ids[i], b = ids[nbr[k]];
        const std::uint64_t key = pairKey(a, b);
        const auto it = std::lower_bound(m_keyed.begin(), m_keyed.end(), key,
                                         [](const HistoryEntry& e, std::uint64_t v) { return e.key < v; });
        if (it != m_keyed.end() && it->key == key) m_pair[k] = a < b ? it->delta_t_m : Vec3(-it->delta_t_m);
      }
  m_keyed.clear();
  m_attached = true;
}

void ContactState::describeWalls(Archive& ar) {
  ar.vec3s("wall history", m_wall);
  ar.require(m_wall.size() == m_particles * m_walls, "wall history does not match the particles and walls");
}

void ContactState::describePairs(Archive& ar) {
  ar.sequence("pair history", m_keyed, sizeof(std::uint64_t) + 3 * sizeof(double), [&](HistoryEntry& h) {
    ar.pod("pair history", h.key);
    ar.vec3("pair history", h.delta_t_m);
  });
}

void ContactState::describeFrame(Archive& ar, std::size_t particles, std::size_t parts) {
  if (ar.reading()) setFrame(true);
  ar.require(m_frame.size() == particles, "frame contacts do not match the particles");
  for (auto& slots : m_frame)
    for (auto& slot : slots) {
      ar.pod("frame contacts", slot.part);
      ar.require(slot.part == kNoFramePart || slot.part < parts, "frame contact names no part");
      ar.vec3("frame contacts", slot.normal);
      ar.vec3("frame contacts", slot.history);
      ar.pod("frame contacts", slot.rolling_capacity);
    }
}

}  // namespace poreflow::engine
