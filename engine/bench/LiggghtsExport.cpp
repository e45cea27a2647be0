#include "engine/bench/LiggghtsExport.hpp"

#include <fstream>

#include "engine/core/Error.hpp"
#include "engine/frame/FrameMesh.hpp"

namespace poreflow::engine {

void writeLiggghtsData(const Simulation& sim, const std::string& path, const std::string& what) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write " + path);
  out.precision(17);
  const ParticleStore& p = sim.particles();
  const Box& b = sim.config().box;
  out << "LIGGGHTS data file written by poreflow: " << what << "\n\n"
      << p.size() << " atoms\n1 atom types\n\n"
      << b.lo_m.x() << ' ' << b.hi_m.x() << " xlo xhi\n"
      << b.lo_m.y() << ' ' << b.hi_m.y() << " ylo yhi\n"
      << b.lo_m.z() << ' ' << b.hi_m.z() << " zlo zhi\n\nAtoms\n\n";
  const double rho = sim.config().materials[0].density_kg_m3;
  for (std::size_t i = 0; i < p.size(); ++i)
    out << i + 1 << " 1 " << 2.0 * p.radius[i] << ' ' << rho << ' ' << p.x[i] << ' ' << p.y[i] << ' ' << p.z[i] << '\n';
  out << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    out << i + 1 << ' ' << p.vx[i] << ' ' << p.vy[i] << ' ' << p.vz[i] << ' ' << p.wx[i] << ' ' << p.wy[i] << ' '
        << p.wz[i] << '\n';
  if (!out) throw InputError("error writing " + path);
}

void writeLiggghtsFrameMesh(const Simulation& sim, const std::string& path, const std::string& what) {
  // LIGGGHTS sees the frame as triangles: 6 per strut half and an octahedron per node keep its
  // mesh from dominating its cost; poreflow's parts are exact. LIGGGHTS assigns each triangle by
  // its centroid and drops those outside the box: struts that cross the periodic y faces are
  // wrapped, and the decks widen the box in x beyond the walls for the face struts lying on them.
  frame::TriangleMesh mesh = frame::frameSurface(*sim.frame(), 6, 0);
  frame::wrapPeriodicY(mesh, sim.config().box.lo_m.y(), sim.config().box.hi_m.y());
  frame::writeStl(mesh, path, what);
}

}  // namespace poreflow::engine
