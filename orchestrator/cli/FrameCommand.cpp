// `poreflow frame`: builds the paper's Voronoi frame, prints its figures (N_D, struts, V_F, D,
// V_p statistics), and writes it as VTK and STL.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/frame/FrameMesh.hpp"
#include "engine/frame/FrameVolume.hpp"
#include "engine/frame/VoronoiFrame.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;

namespace {
constexpr const char* kUsage =
    "usage: poreflow frame [--lx-mm 6] [--ly-mm 3] [--lz-mm 20] [--spacing-mm 1]\n"
    "                      [--spacing-x-mm S --spacing-y-mm S --spacing-z-mm S] [--seed N]\n"
    "                      [--section-mm2 0.0104] [--taper 0.6] [--periodic-y] [--samples N]\n"
    "                      [--vtk FILE] [--stl FILE] [--mesh-segments 8] [--node-levels 2]\n"
    "                      [--wrap-y] [--json]\n"
    "Builds the paper's Voronoi frame (Appendix A; lengths in mm) and prints its cells N_D, struts,\n"
    "solid volume V_F, mean pore size D and the pores' volumes V_p (Monte Carlo with N samples,\n"
    "default 2,000,000). --vtk and --stl write its surface (metres): each strut half as a prism of\n"
    "--mesh-segments sides, each node as an octahedron subdivided --node-levels times (0: the\n"
    "octahedron); --wrap-y moves each triangle into the periodic box by its centroid, as LIGGGHTS's\n"
    "mesh walls need. --json prints one object.\n"
    "Exit status: 0 done; 2 bad usage or a frame too large to build.\n";

constexpr double kMm3 = 1e9;  ///< mm^3 per m^3

/// What `poreflow frame` builds and what it prints and writes.
struct FrameOptions {
  frame::FrameSpec spec;
  long long samples = 2000000;  ///< Monte Carlo samples of V_F and V_p
  bool json = false;
  std::string vtk_path, stl_path;
  long long segments = 8, node_levels = 2;  ///< the mesh's prism sides, the node octahedra's subdivisions
  bool wrap_y = false;
};

/// The command line -> the options, checked and the spec validated; throws InputError naming the
/// option.
FrameOptions parseFrameOptions(const Args& args) {
  FrameOptions o;
  frame::FrameSpec& spec = o.spec;
  std::optional<double> spacing_mm, spacing_mm_axis[3];
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    auto value = [&]() -> const std::string& { return optionValue(args, k); };
    if (a == "--lx-mm") spec.box_m.x() = 1e-3 * numberOption(a, value());
    else if (a == "--ly-mm") spec.box_m.y() = 1e-3 * numberOption(a, value());
    else if (a == "--lz-mm") spec.box_m.z() = 1e-3 * numberOption(a, value());
    else if (a == "--spacing-mm") spacing_mm = numberOption(a, value());
    else if (a == "--spacing-x-mm") spacing_mm_axis[0] = numberOption(a, value());
    else if (a == "--spacing-y-mm") spacing_mm_axis[1] = numberOption(a, value());
    else if (a == "--spacing-z-mm") spacing_mm_axis[2] = numberOption(a, value());
    else if (a == "--section-mm2") spec.mean_section_m2 = 1e-6 * numberOption(a, value());
    else if (a == "--taper") spec.mid_to_end_area_ratio = numberOption(a, value());
    else if (a == "--seed") {
      const long long s = integerOption(a, value());
      if (s < 0) throw InputError("--seed must be >= 0");
      spec.seed = static_cast<std::uint64_t>(s);
    } else if (a == "--samples") o.samples = integerOption(a, value());
    else if (a == "--vtk") o.vtk_path = value();
    else if (a == "--stl") o.stl_path = value();
    else if (a == "--json") o.json = true;
    else if (a == "--mesh-segments") o.segments = integerOption(a, value());
    else if (a == "--node-levels") o.node_levels = integerOption(a, value());
    else if (a == "--wrap-y") o.wrap_y = true;
    else if (a == "--periodic-y") spec.periodic_y = true;
    else throw InputError("unknown option '" + a + "'");
  }
  if (o.segments < 3 || o.segments > 64) throw InputError("--mesh-segments must lie in [3, 64]");
  if (o.node_levels < 0 || o.node_levels > 4) throw InputError("--node-levels must lie in [0, 4]");
  // One spacing for all three axes, then any axis's own.
  if (spacing_mm) spec.spacing_x_m = spec.spacing_y_m = spec.spacing_z_m = 1e-3 * *spacing_mm;
  if (spacing_mm_axis[0]) spec.spacing_x_m = 1e-3 * *spacing_mm_axis[0];
  if (spacing_mm_axis[1]) spec.spacing_y_m = 1e-3 * *spacing_mm_axis[1];
  if (spacing_mm_axis[2]) spec.spacing_z_m = 1e-3 * *spacing_mm_axis[2];
  if (o.samples < 1000 || o.samples > 1000000000LL)
    throw InputError("--samples must lie in [1000, 1e9] (got " + std::to_string(o.samples) + ")");
  spec.validate();
  return o;
}

/// The mean pore volume with V_F = S x total strut length, the nominal volume (overlaps and the
/// parts outside the box counted): the paper's figures (D 1.21 mm, <V_p> 0.937 mm^3) match this one.
double nominalPoreVolume_m3(const frame::Frame& f, const frame::FrameVolumes& v) {
  return (v.box_m3 - f.strutVolume_m3()) / static_cast<double>(v.cells);
}

/// The diameter of a sphere of volume V_p: the pore size D.
double poreSize_m(double pore_m3) { return std::cbrt(6.0 * pore_m3 / engine::kPi); }

/// The frame's figures in mm and mm^3, in the order --json prints them.
nlohmann::ordered_json frameFigures(const frame::FrameSpec& spec, const frame::Frame& f, const frame::FrameVolumes& v,
                                    const frame::Lattice& lattice) {
  nlohmann::ordered_json out;
  out["lx_mm"] = spec.box_m.x() * 1e3;
  out["ly_mm"] = spec.box_m.y() * 1e3;
  out["lz_mm"] = spec.box_m.z() * 1e3;
  out["spacing_mm"] = {lattice.spacing_m[0] * 1e3, lattice.spacing_m[1] * 1e3, lattice.spacing_m[2] * 1e3};
  out["seed"] = spec.seed;
  out["cells"] = v.cells;
  out["struts"] = f.strutCount();
  out["nodes"] = f.nodeCount();
  out["periodic_y"] = spec.periodic_y;
  out["strut_length_mm"] = f.totalStrutLength_m() * 1e3;
  out["section_mm2"] = spec.mean_section_m2 * 1e6;
  out["strut_end_diameter_mm"] = 2e3 * f.struts.front().end_radius_m;
  out["strut_mid_diameter_mm"] = 2e3 * f.struts.front().mid_radius_m;
  out["V_mm3"] = v.box_m3 * kMm3;
  out["V_F_mm3"] = v.frame_m3 * kMm3;
  out["V_F_stderr_mm3"] = v.frame_stderr_m3 * kMm3;
  out["strut_volume_mm3"] = f.strutVolume_m3() * kMm3;
  out["D_mm"] = v.pore_size_m * 1e3;
  const double nominal_pore_m3 = nominalPoreVolume_m3(f, v);
  out["D_nominal_mm"] = poreSize_m(nominal_pore_m3) * 1e3;
  out["mean_Vp_nominal_mm3"] = nominal_pore_m3 * kMm3;
  out["mean_Vp_mm3"] = v.mean_pore_m3 * kMm3;
  out["std_Vp_mm3"] = v.std_pore_m3 * kMm3;
  out["samples"] = v.samples;
  return out;
}

/// Writes the frame's surface to --vtk and --stl (metres); returns its number of triangles.
std::size_t writeSurface(const FrameOptions& o, const frame::Frame& f) {
  frame::TriangleMesh mesh = frame::frameSurface(f, static_cast<int>(o.segments), static_cast<int>(o.node_levels));
  if (o.wrap_y) frame::wrapPeriodicY(mesh, 0.0, o.spec.box_m.y());
  if (!o.vtk_path.empty()) frame::writeVtk(mesh, o.vtk_path);
  if (!o.stl_path.empty()) frame::writeStl(mesh, o.stl_path);
  return mesh.triangles.size();
}

/// The figures as the text table, then the files written.
void printFigures(const FrameOptions& o, const frame::Frame& f, const frame::FrameVolumes& v,
                  const frame::Lattice& lattice) {
  const frame::FrameSpec& spec = o.spec;
  std::printf("frame %g x %g x %g mm, lattice spacing %g/%g/%g mm, seed %llu\n", spec.box_m.x() * 1e3,
              spec.box_m.y() * 1e3, spec.box_m.z() * 1e3, lattice.spacing_m[0] * 1e3, lattice.spacing_m[1] * 1e3,
              lattice.spacing_m[2] * 1e3, static_cast<unsigned long long>(spec.seed));
  std::printf("cells N_D           %zu\n", v.cells);
  std::printf("struts              %zu (%.1f mm in all), nodes %zu%s\n", f.strutCount(), f.totalStrutLength_m() * 1e3,
              f.nodeCount(), spec.periodic_y ? ", periodic in y" : "");
  std::printf("V                   %.3f mm^3\n", v.box_m3 * kMm3);
  std::printf("V_F                 %.3f +- %.3f mm^3 (struts alone %.3f mm^3)\n", v.frame_m3 * kMm3,
              v.frame_stderr_m3 * kMm3, f.strutVolume_m3() * kMm3);
  std::printf("D                   %.4f mm (with V_F = S L, the nominal volume: %.4f mm)\n", v.pore_size_m * 1e3,
              poreSize_m(nominalPoreVolume_m3(f, v)) * 1e3);
  std::printf("<V_p>, std(V_p)     %.4f, %.4f mm^3\n", v.mean_pore_m3 * kMm3, v.std_pore_m3 * kMm3);
  if (!o.vtk_path.empty()) std::printf("wrote %s\n", o.vtk_path.c_str());
  if (!o.stl_path.empty()) std::printf("wrote %s\n", o.stl_path.c_str());
}
}  // namespace

int frameCommand(const Args& args) {
  if (wantsHelp(args)) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  FrameOptions o;
  try {
    o = parseFrameOptions(args);
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow frame: %s\n", e.what());
    return 2;
  }

  const frame::Frame f = frame::buildVoronoiFrame(o.spec);
  const frame::FrameVolumes v = frame::measureFrameVolumes(f, static_cast<std::size_t>(o.samples));
  const frame::Lattice lattice = frame::latticeOf(o.spec);
  nlohmann::ordered_json out = frameFigures(o.spec, f, v, lattice);
  try {
    if (!o.vtk_path.empty() || !o.stl_path.empty()) out["triangles"] = writeSurface(o, f);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "poreflow frame: %s\n", e.what());
    return 1;
  }

  if (o.json) std::printf("%s\n", out.dump().c_str());
  else printFigures(o, f, v, lattice);
  return 0;
}

}  // namespace poreflow::cli
