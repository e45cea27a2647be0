#pragma once
/// @file FillCache.hpp
/// The settled fills kept for reuse (engine/experiment/Experiment.hpp, FillStore): one file per
/// fill hash, `<dir>/<fill_hash>.pffill`, a job checkpoint of the state at the settling's end.
/// Jobs with one fill hash settle to that state bit for bit, so a job that finds its hash here
/// starts at the release. Files are written whole (a unique temporary, then a rename), so
/// workers, processes or nodes that settle the same fill at once never leave a torn one, and a
/// fill kept by another poreflow version (which the job refuses) is replaced by the job's own.
#include <filesystem>
#include <optional>
#include <string>

#include "engine/experiment/Experiment.hpp"

namespace poreflow::jobdir {

class FillCache {
 public:
  /// `dir` is made when the first fill is kept.
  explicit FillCache(std::filesystem::path dir);

  /// The bytes kept for the hash, or nothing; throws engine::IoError for a file it cannot read.
  std::optional<std::string> find(const std::string& fill_hash) const;
  /// Keeps the bytes, replacing what was kept for the hash; throws engine::IoError.
  void keep(const std::string& fill_hash, const std::string& bytes) const;
  /// find and keep as a job's hooks.
  engine::experiment::FillStore store() const;

 private:
  /// The file of a fill hash; throws engine::InputError unless it is 16 lowercase hex digits.
  std::filesystem::path fileOf(const std::string& fill_hash) const;
  std::filesystem::path m_dir;
};

}  // namespace poreflow::jobdir
