#pragma once
/// @file ContactState.hpp
/// The contact history a simulation carries from one step to the next, with one owner: the
/// tangential spring of every pair, of every (particle, wall) and of each particle's frame
/// contacts. It follows the particles when they are re-sorted, removed or added, and describes
/// its own checkpoint sections (Archive.hpp). A new per-particle or per-contact quantity is
/// added here, in permute/compact and in its section, and nowhere else.
#include <array>
#include <vector>

#include "engine/core/Archive.hpp"
#include "engine/core/NeighbourList.hpp"
#include "engine/core/Types.hpp"

namespace poreflow::engine {

inline constexpr std::uint32_t kNoFramePart = ~0u;

/// A particle's contact with the frame, as the force loop keeps it between steps.
struct FrameContactSlot {
  std::uint32_t part = kNoFramePart;  ///< strut index, struts + node index, or + plate index
  Vec3 normal = Vec3::Zero();
  Vec3 history = Vec3::Zero();    ///< delta_T [m]
  double rolling_capacity = 0.0;  ///< mu_r |F_N| R [N m]
};
inline constexpr std::size_t kMaxFrameContacts = 4;
using FrameSlots = std::array<FrameContactSlot, kMaxFrameContacts>;

/// Contact history of one pair, keyed by the particles' stable ids so that it survives
/// re-sorting, rebuilds, periodic wrap and checkpoints. delta_T is stored as seen from the
/// particle with the smaller id.
struct HistoryEntry {
  std::uint64_t key;  ///< (min id << 32) | max id
  Vec3 delta_t_m;
};

inline std::uint64_t pairKey(ParticleId a, ParticleId b) {
  return a < b ? (std::uint64_t{a} << 32) | b : (std::uint64_t{b} << 32) | a;
}

class ContactState {
 public:
  explicit ContactState(std::size_t walls = 0, std::size_t particles = 0)
      : m_walls(walls), m_particles(particles), m_wall(walls * particles, Vec3::Zero()) {}

  // --- per particle: walls and frame, in the particles' index order ---
  std::size_t particleCount() const { return m_particles; }
  void addParticle();
  /// New index k holds old index order[k], as ParticleStore::permute.
  void permute(const std::vector<ParticleIndex>& order);
  /// Keeps the particles with keep[i] set, in order, as ParticleStore::compact.
  void compact(const std::vector<char>& keep);
  /// With a frame every particle has kMaxFrameContacts slots, all empty here; without one, none.
  void setFrame(bool present);
  bool hasFrame() const { return m_has_frame; }

  /// delta_T of particle i on wall w [m].
  Vec3& wall(std::size_t i, std::size_t w) { return m_wall[i * m_walls + w]; }
  FrameSlots& frame(std::size_t i) { return m_frame[i]; }
  const FrameSlots& frame(std::size_t i) const { return m_frame[i]; }
  /// Frame contacts of particle i (0 without a frame).
  int frameContactCount(std::size_t i) const;

  // --- pairs: parallel to the neighbour list's pairs while attached, keyed by ids while not ---
  /// delta_T per pair of the attached list, as seen from the row particle.
  std::vector<Vec3>& pairs() { return m_pair; }
  const std::vector<Vec3>& pairs() const { return m_pair; }
  bool pairsAttached() const { return m_attached; }
  /// Before the list's pairs change: their histories, keyed. Nothing if already detached.
  void detachPairs(const NeighbourList& list, const std::vector<ParticleId>& ids);
  /// After a build: the kept histories onto the new pairs (pairs not found start from zero).
  void attachPairs(const NeighbourList& list, const std::vector<ParticleId>& ids);
  /// The non-zero histories keyed by ids, sorted by key, attached or not.
  std::vector<HistoryEntry> keyedPairs(const NeighbourList& list, const std::vector<ParticleId>& ids) const;
  /// A copy with its pairs detached, the form a checkpoint holds.
  ContactState detached(const NeighbourList& list, const std::vector<ParticleId>& ids) const;

  // --- checkpoint: Checkpoint.cpp places these sections in its file's order. A state is
  // described detached(), its pairs keyed; the reader's is constructed for the particles and
  // walls it expects, and attached once the list is rebuilt. ---
  void describeWalls(Archive& ar);
  void describePairs(Archive& ar);
  /// The frame slots of `particles` particles, naming parts below `parts`.
  void describeFrame(Archive& ar, std::size_t particles, std::size_t parts);

 private:
  std::size_t m_walls;
  std::size_t m_particles;
  std::vector<Vec3> m_wall;  ///< [particle * walls + wall]
  bool m_has_frame = false;
  std::vector<FrameSlots> m_frame;  ///< per particle, with a frame
  bool m_attached = false;
  std::vector<Vec3> m_pair;           ///< attached: per pair of the list
  std::vector<HistoryEntry> m_keyed;  ///< detached: sorted by key
};

}  // namespace poreflow::engine
