#pragma once
/// @file JobDirectory.hpp
/// A job's directory, the one definition of it that `poreflow run`, the daemon and a batch
/// executor share:
///   job.json          the canonical spec (written when a run starts)
///   checkpoint.pfjob  the last good checkpoint (periodic, at the release, on stop, at the end)
///   series.json       the exits, Q(t) and KE(t), then result.json: the result document (its
///                     presence means the run finished)
///   progress.log      one JSON object per progress report, appended
///   vtk/              particle snapshots and the frame's surface, when asked for
///   .lock             held (flock) by the run working in the directory
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "engine/experiment/JobSpec.hpp"

namespace poreflow::jobdir {

namespace fs = std::filesystem;

/// Another run holds the directory's lock.
class JobDirectoryBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class JobDirectory {
 public:
  /// Creates `dir` if need be (with `create`; else a missing one is an engine::InputError) and
  /// takes its lock at once; throws JobDirectoryBusy when another process holds it,
  /// engine::IoError when the directory cannot be made.
  explicit JobDirectory(const fs::path& dir, bool create = true);
  ~JobDirectory();
  JobDirectory(const JobDirectory&) = delete;
  JobDirectory& operator=(const JobDirectory&) = delete;

  const fs::path& path() const { return m_dir; }
  fs::path jobFile() const { return m_dir / "job.json"; }
  fs::path checkpointFile() const { return m_dir / "checkpoint.pfjob"; }
  fs::path resultFile() const { return m_dir / "result.json"; }
  fs::path seriesFile() const { return m_dir / "series.json"; }
  fs::path logFile() const { return m_dir / "progress.log"; }
  fs::path vtkDir() const { return m_dir / "vtk"; }

  /// The spec of the job.json there, or nullopt when there is none.
  std::optional<nlohmann::json> storedSpec() const;
  bool hasCheckpoint() const { return fs::exists(checkpointFile()); }
  bool hasResult() const { return fs::exists(resultFile()); }

  /// Refuses (engine::InputError) a run of `spec` here when the directory holds another job's
  /// files, naming the fields that differ. With `resume`, a job of the same setup and another
  /// window is this job's extension and passes.
  void checkHolds(const engine::experiment::JobSpec& spec, bool resume) const;
  /// The checkpoint's bytes, or nullopt when there is none.
  std::optional<std::string> readCheckpoint() const;

  void writeJob(const engine::experiment::JobSpec& spec) const;
  /// series.json, then result.json, each atomically.
  void writeResult(const nlohmann::json& result, const nlohmann::json& series) const;
  void writeCheckpoint(const std::string& bytes) const;
  /// Appends one line; a failure is the caller's to report.
  void appendLog(const std::string& line) const;

 private:
  fs::path m_dir;
  int m_lock_fd = -1;
};

}  // namespace poreflow::jobdir
