#pragma once
/// @file PooledClogs.hpp
/// The clog statistics of one point of the phase diagram from its replicas (the same point,
/// other packing seeds): their clog lifetimes pooled and refitted together (not an average of
/// alphas, which would weigh a replica of 10 clogs like one of 1000), with the bootstrap CI of
/// the pooled fit.
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/stats/ClogStatistics.hpp"

namespace poreflow::engine::experiment {

/// What one replica's result says of its clogs (result document, "clogs").
struct ReplicaClogs {
  std::vector<double> clog_durations_s;   ///< complete clogs
  std::optional<double> censored_clog_s;  ///< the clog open at the end, if any
  bool arrested = false;
  std::vector<std::size_t> avalanche_sizes;  ///< complete avalanches
};

struct PooledClogs {
  int replicas = 0;
  int arrested = 0;         ///< replicas that ended in permanent arrest
  std::size_t n_clogs = 0;  ///< complete clogs over all replicas
  TailFit tail;
  std::optional<double> mean_avalanche_size;  ///< <s> over the complete avalanches of all replicas
  /// Clogged when a replica arrested (an observed arrest outranks a fit, as for one run), or
  /// the pooled alpha <= 1; intermittent when it is > 1; continuous when no replica clogged;
  /// undecided with too few clogs for a fit, or no replica.
  FlowState state = FlowState::Undecided;
  bool state_certain = false;  ///< as ClogStats::state_certain, for the pooled fit
};

PooledClogs poolReplicas(const std::vector<ReplicaClogs>& replicas, int min_tail = 10, int bootstrap = 1000,
                         std::uint64_t seed = 20091130);

}  // namespace poreflow::engine::experiment
