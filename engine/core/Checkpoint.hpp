#pragma once
/// @file Checkpoint.hpp
/// Checkpoint and restore of a Simulation's complete state: configuration, particles, contact
/// history (pairs, walls and frame), walls, the porous frame if any, neighbour-list reference
/// positions, RNG and time.
///
/// File layout (little-endian, as written by x86-64 and ARM64):
///   8 bytes  magic "PFCKPT\0\n"
///   u32      format version (kCheckpointVersion)
///   u64      payload length in bytes
///   payload
///   u64      FNV-1a 64 hash of the payload
/// Written to "<path>.tmp", flushed and fsync'ed, then renamed over <path>, so a crash leaves
/// either the old or the new file, never a torn one. Restoring and stepping on gives bitwise
/// the trajectory the run would have had without stopping (same thread count or not).
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/Archive.hpp"
#include "engine/core/Simulation.hpp"

namespace poreflow::engine {

inline constexpr std::uint32_t kCheckpointVersion =
    3;  ///< 2 adds the frame, 3 the model switches; 1 and 2 are still read

/// The checkpoint container of the layout above, for any payload: `magic` (8 bytes), the
/// format version, the payload's length, the payload, its FNV-1a 64. The engine's checkpoints
/// and the experiment's job checkpoints both use it.
using ContainerMagic = char[8];
std::string packContainer(const ContainerMagic& magic, std::uint32_t version, std::string_view payload);

struct Container {
  std::uint32_t version = 0;
  std::string_view payload;  ///< a view into the bytes given to unpackContainer
};
/// Checks the magic, the length and the checksum (not the version: the caller knows which it
/// reads). Throws CheckpointError prefixed by `source` ("<source>: checksum mismatch, ...").
Container unpackContainer(std::string_view bytes, const ContainerMagic& magic, const std::string& source);

/// Serialises the state to bytes (the payload framed as above).
std::string checkpointBytes(const Simulation& sim);

/// The named sections of a checkpoint's payload (before its container) as the writer laid them
/// out and as the reader found them. Both sides run one description, so they agree; the
/// round-trip test compares them and each section's bytes.
struct CheckpointLayout {
  std::string payload;
  std::vector<Archive::Section> written, read;
};
CheckpointLayout checkpointLayout(const Simulation& sim, ThreadPool& pool);

/// Writes checkpointBytes(sim) to path atomically. Throws IoError on I/O failure.
void saveCheckpoint(const Simulation& sim, const std::string& path);

/// Writes bytes to "<path>.tmp", fsync's it and renames it over path, so a crash leaves the old
/// file or the new one. Throws IoError naming the file on I/O failure.
void writeFileAtomically(const std::string& path, const std::string& bytes);
/// The whole file's bytes (a checkpoint, a kept fill). Throws IoError naming the file when it
/// cannot be opened.
std::string readFileBytes(const std::string& path);

/// Reads a checkpoint; throws CheckpointError naming the problem (missing file, bad magic,
/// unknown version, truncation, checksum mismatch, inconsistent contents).
std::unique_ptr<Simulation> loadCheckpoint(const std::string& path, ThreadPool& pool);
std::unique_ptr<Simulation> restoreFromBytes(const std::string& bytes, ThreadPool& pool,
                                             const std::string& source = "checkpoint");

}  // namespace poreflow::engine
