#pragma once
/// @file FrameVolume.hpp
/// The frame's volume V_F, every cell's pore volume V_p, and the pore size D of the paper's
/// Eq. A2, D = (6 (V - V_F) / (pi N_D))^(1/3), by Monte Carlo.
#include <cstdint>
#include <vector>

#include "engine/core/frame/Frame.hpp"

namespace poreflow::engine::frame {

struct FrameVolumes {
  std::size_t samples = 0;
  std::size_t cells = 0;         ///< N_D, one per Voronoi seed
  double box_m3 = 0.0;           ///< V
  double frame_m3 = 0.0;         ///< V_F
  double frame_stderr_m3 = 0.0;  ///< its standard error, V sqrt(p (1 - p) / samples)
  std::vector<double> pore_m3;   ///< V_p of each cell (its volume outside the frame)
  double mean_pore_m3 = 0.0;     ///< <V_p> = (V - V_F) / N_D
  /// Spread of V_p over the cells. Each V_p also carries sampling noise of relative size
  /// ~1/sqrt(samples/cells); that variance is subtracted here.
  double std_pore_m3 = 0.0;
  double pore_size_m = 0.0;  ///< D (Eq. A2)
};

/// Samples `samples` points uniformly in the box (with their own seed): each point is in the
/// frame or not, and belongs to the cell of its nearest seed. V_p of a cell is its exact
/// (polyhedron) volume less its sampled share of V_F.
FrameVolumes measureFrameVolumes(const Frame& frame, std::size_t samples, std::uint64_t seed = 7);

}  // namespace poreflow::engine::frame
