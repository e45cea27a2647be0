#include "engine/stats/PooledClogs.hpp"

namespace poreflow::engine::experiment {

PooledClogs poolReplicas(const std::vector<ReplicaClogs>& replicas, int min_tail, int bootstrap, std::uint64_t seed) {
  PooledClogs p;
  p.replicas = static_cast<int>(replicas.size());
  std::vector<double> complete, censored;
  std::size_t avalanches = 0, avalanche_exits = 0;
  for (const ReplicaClogs& r : replicas) {
    complete.insert(complete.end(), r.clog_durations_s.begin(), r.clog_durations_s.end());
    // A censored length 0 (arrest at the last exit) says nothing about the tail.
    if (r.censored_clog_s && *r.censored_clog_s > 0) censored.push_back(*r.censored_clog_s);
    p.arrested += r.arrested;
    for (std::size_t s : r.avalanche_sizes) avalanche_exits += s;
    avalanches += r.avalanche_sizes.size();
  }
  p.n_clogs = complete.size();
  if (avalanches > 0) p.mean_avalanche_size = static_cast<double>(avalanche_exits) / static_cast<double>(avalanches);
  p.tail = fitTailWithBootstrap(complete, censored, min_tail, bootstrap, seed);
  if (replicas.empty()) return p;
  if (p.arrested > 0) {
    p.state = FlowState::Clogged;
    p.state_certain = true;
  } else if (complete.empty() && censored.empty()) {
    p.state = FlowState::Continuous;
    p.state_certain = true;
  } else if (!p.tail.fit) {
    p.state = FlowState::Undecided;
  } else if (p.tail.fit->alpha <= 1) {
    p.state = FlowState::Clogged;
    p.state_certain = p.tail.alpha_ci && (*p.tail.alpha_ci)[1] <= 1;
  } else {
    p.state = FlowState::Intermittent;
    p.state_certain = p.tail.alpha_ci && (*p.tail.alpha_ci)[0] > 1;
  }
  return p;
}

}  // namespace poreflow::engine::experiment
