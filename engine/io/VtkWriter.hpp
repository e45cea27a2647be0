#pragma once
/// @file VtkWriter.hpp
/// Particle output as legacy VTK PolyData (one vertex per sphere), which ParaView opens
/// directly; render with the Glyph filter, "Sphere" glyphs scaled by the radius array.
#include <string>

#include "engine/core/Simulation.hpp"

namespace poreflow::engine {

/// Writes positions [m] and the point arrays radius [m], velocity [m/s], omega [rad/s] and id.
/// Throws InputError when the file cannot be written.
void writeParticlesVtk(const Simulation& sim, const std::string& path);

}  // namespace poreflow::engine
