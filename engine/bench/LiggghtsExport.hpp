#pragma once
/// @file LiggghtsExport.hpp
/// A simulation's state as LIGGGHTS 3.8 reads it, so that both codes start from one state
/// (tests/bench/compare_liggghts.sh, tests/validation/liggghts/compare_discharge.sh).
#include <string>

#include "engine/core/Simulation.hpp"

namespace poreflow::engine {

/// Writes the current particles as a LIGGGHTS data file (atom_style granular); `what` goes in
/// its title line.
void writeLiggghtsData(const Simulation& sim, const std::string& path, const std::string& what);

/// Writes the simulation's frame (it must have one) as an ASCII STL for a LIGGGHTS mesh wall.
void writeLiggghtsFrameMesh(const Simulation& sim, const std::string& path, const std::string& what);

}  // namespace poreflow::engine
