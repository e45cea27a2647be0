#pragma once
/// @file PhaseDiagram.hpp
/// The phase diagram in the plane of two of the axes (D_over_dp, mu_s, e, Lx_mm), the others
/// fixed, assembled from the jobs and their results: per cell the replicas' clogs pooled and
/// refitted (engine/stats/PooledClogs.hpp); and Fr_m against D/dp over the continuous-flow
/// results with the Eq. 2 fit (engine/stats/FroudeFit.hpp). Both pool the jobs of one study
/// setup (engine/experiment/JobSpec.hpp): the one asked for, else the paper's protocol where it
/// has jobs, else the setup with the most; the answer lists the setups present and how each
/// differs from the paper's. A result never changes once stored, so each job's clogs and each
/// cell's pooled fit are computed once and kept.
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/stats/PooledClogs.hpp"
#include "orchestrator/store/Database.hpp"

namespace poreflow::diagram {

struct DiagramQuery {
  std::string x, y;                      ///< two distinct axes
  std::map<std::string, double> fixed;   ///< the other two, by axis name
  std::optional<std::int64_t> sweep_id;  ///< only this sweep's jobs
  std::optional<std::string> setup;      ///< a study setup's hash; else the default choice
};

struct FroudeQuery {
  std::optional<double> mu_s, e, Lx_mm;
  std::optional<std::int64_t> sweep_id;
  std::optional<std::string> setup;
};

class PhaseDiagram {
 public:
  explicit PhaseDiagram(std::filesystem::path data_dir) : m_data_dir(std::move(data_dir)) {}

  /// {"x", "y", "fixed", "setup", "setups", "cells": [{x, y, "state", "alpha", "alpha_ci",
  /// "p_alpha_gt_1", "state_certain", "n_clogs", "replicas", "jobs", "pending",
  /// "mean_avalanche_size", "Fr_m", "job_ids", "setup"}]}; "state" is "pending" for a cell with
  /// jobs but no result yet; "setups" are those with jobs at the fixed values, each {"hash",
  /// "paper", "jobs", "differences": [{"field", "value", "paper"}]}, "setup" the one pooled.
  /// The answer as JSON text. `version` is the store's state version
  /// (queue::JobQueue::stateVersion()): an answer is kept and served again until it changes.
  std::string diagram(store::Database& reader, const DiagramQuery& q, std::uint64_t version);
  /// {"points": [{D_over_dp, mu_s, e, Lx_mm, Fr_m, job_id}], "fit": {...} or null, "paper": {...},
  /// "setup", "setups"}: the continuous results of one setup, chosen as for the diagram.
  nlohmann::json froude(store::Database& reader, const FroudeQuery& q);

 private:
  engine::experiment::ReplicaClogs replicaClogs(std::int64_t job_id, const std::string& result_path);
  /// The cell's pooled statistics, computed once per set of jobs (under m_mutex).
  engine::experiment::PooledClogs pooled(const std::vector<std::int64_t>& job_ids,
                                         const std::vector<std::string>& paths);

  nlohmann::json assemble(store::Database& reader, const DiagramQuery& q);

  std::filesystem::path m_data_dir;
  std::mutex m_mutex;
  std::mutex m_answers_mutex;
  std::map<std::string, std::pair<std::uint64_t, std::string>> m_answers;  ///< by query
  std::map<std::int64_t, engine::experiment::ReplicaClogs> m_replicas;
  std::map<std::vector<std::int64_t>, engine::experiment::PooledClogs> m_cells;
};

}  // namespace poreflow::diagram
