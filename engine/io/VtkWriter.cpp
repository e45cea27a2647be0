#include "engine/io/VtkWriter.hpp"

#include <cstdio>
#include <fstream>

#include "engine/core/Error.hpp"

namespace poreflow::engine {

void writeParticlesVtk(const Simulation& sim, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write VTK file " + path);
  out.precision(9);
  const ParticleStore& p = sim.particles();
  const std::size_t n = p.size();
  out << "# vtk DataFile Version 3.0\n"
      << "poreflow particles step " << sim.stepCount() << " time " << sim.time() << " s\n"
      << "ASCII\nDATASET POLYDATA\nPOINTS " << n << " double\n";
  for (std::size_t i = 0; i < n; ++i) out << p.x[i] << ' ' << p.y[i] << ' ' << p.z[i] << '\n';
  out << "VERTICES " << n << ' ' << 2 * n << '\n';
  for (std::size_t i = 0; i < n; ++i) out << "1 " << i << '\n';
  out << "POINT_DATA " << n << "\nSCALARS radius double 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) out << p.radius[i] << '\n';
  out << "SCALARS id int 1\nLOOKUP_TABLE default\n";
  for (std::size_t i = 0; i < n; ++i) out << p.id[i] << '\n';
  out << "VECTORS velocity double\n";
  for (std::size_t i = 0; i < n; ++i) out << p.vx[i] << ' ' << p.vy[i] << ' ' << p.vz[i] << '\n';
  out << "VECTORS omega double\n";
  for (std::size_t i = 0; i < n; ++i) out << p.wx[i] << ' ' << p.wy[i] << ' ' << p.wz[i] << '\n';
  if (!out) throw InputError("error while writing VTK file " + path);
}

}  // namespace poreflow::engine
