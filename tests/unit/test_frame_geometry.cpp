// The Voronoi frame (engine/frame/): cells, struts, volumes and the pore size D against the
// paper's Appendix A, the Monte Carlo against exact volumes, bad parameters, mesh output.
#include <gtest/gtest.h>

#include <unistd.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>

#include "engine/core/Error.hpp"
#include "engine/core/Rng.hpp"
#include "engine/core/frame/FrameContact.hpp"
#include "engine/core/frame/FrameGrid.hpp"
#include "engine/frame/FrameMesh.hpp"
#include "engine/frame/FrameVolume.hpp"
#include "engine/frame/VoronoiFrame.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::frame;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string expectInputError(const FrameSpec& spec) {
  try {
    spec.validate();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

}  // namespace

TEST(FrameGeometry, CellsTileTheBoxAndStrutsStayInside) {
  const Frame f = buildVoronoiFrame(FrameSpec{});
  ASSERT_EQ(f.seeds_m.size(), 360u);  // 6 x 3 x 20 cells of 1 mm, the paper's N_p
  ASSERT_EQ(f.cell_volumes_m3.size(), 360u);
  // The clipped cells partition the box: their volumes sum to it up to rounding.
  const double sum = std::accumulate(f.cell_volumes_m3.begin(), f.cell_volumes_m3.end(), 0.0);
  EXPECT_NEAR(sum, f.boxVolume_m3(), 1e-9 * f.boxVolume_m3());
  for (double v : f.cell_volumes_m3) EXPECT_GT(v, 0.0);
  const double tol = 1e-12;
  for (const Strut& s : f.struts)
    for (const Vec3* p : {&s.a_m, &s.b_m})
      for (int a = 0; a < 3; ++a) {
        EXPECT_GE((*p)[a], f.lo_m[a] - tol);
        EXPECT_LE((*p)[a], f.hi_m[a] + tol);
      }
  // Every strut has the mean section S: pi (re^2 + re rm + rm^2) / 3 = S, rm^2 / re^2 = 0.6.
  const Strut& s = f.struts.front();
  const double re = s.end_radius_m, rm = s.mid_radius_m;
  EXPECT_NEAR(kPi * (re * re + re * rm + rm * rm) / 3.0, 0.0104e-6, 1e-18);
  EXPECT_NEAR(rm * rm / (re * re), 0.6, 1e-12);
}

TEST(FrameGeometry, SameSeedSameFrameOtherSeedOtherFrame) {
  FrameSpec spec;
  const Frame a = buildVoronoiFrame(spec), b = buildVoronoiFrame(spec);
  ASSERT_EQ(a.struts.size(), b.struts.size());
  for (std::size_t k = 0; k < a.struts.size(); ++k) EXPECT_EQ(a.struts[k].a_m, b.struts[k].a_m);
  spec.seed = 2;
  const Frame c = buildVoronoiFrame(spec);
  EXPECT_NE(a.seeds_m.front(), c.seeds_m.front());
}

// The seeds follow Eq. A1: each within R_m = min(a, b, c)/3 of its lattice point on each axis.
TEST(FrameGeometry, SeedsLieInTheirJitterCubes) {
  const Frame f = buildVoronoiFrame(FrameSpec{});
  const double r_m = 1e-3 / 3.0;
  std::size_t k = 0;
  for (int z = 0; z < 20; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 6; ++x, ++k) {
        const Vec3 lattice((x + 0.5) * 1e-3, (y + 0.5) * 1e-3, (z + 0.5) * 1e-3);
        EXPECT_LE((f.seeds_m[k] - lattice).cwiseAbs().maxCoeff(), r_m);
      }
}

// D and <V_p> of the default frame against the paper (D ~ 1.21 mm, <V_p> ~ 0.937 mm^3) over
// several seeds. Two figures: V_F by Monte Carlo inside the box (the volume a particle meets),
// and the nominal S x total strut length, which counts the halves of the face struts outside
// the box and the overlaps at the joints. The paper's figures match the nominal one to its three
// digits (tolerance 0.005 mm and 0.003 mm^3, rounding of the quoted values plus the seed
// spread); the Monte Carlo V_F is smaller, which raises D and <V_p> (by how much over seeds 1-3:
// docs/engine.md, the default frame's table): allowed 1.5% and 3%, about twice that.
TEST(FrameGeometry, DefaultFrameReproducesThePapersPoreSize) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    FrameSpec spec;
    spec.seed = seed;
    const Frame f = buildVoronoiFrame(spec);
    const FrameVolumes v = measureFrameVolumes(f, 400000);
    const double nominal_pore = (v.box_m3 - f.strutVolume_m3()) / static_cast<double>(v.cells);
    const double nominal_d = std::cbrt(6.0 * nominal_pore / kPi);
    EXPECT_NEAR(nominal_d * 1e3, 1.21, 0.005);
    EXPECT_NEAR(nominal_pore * 1e9, 0.937, 0.003);
    EXPECT_NEAR(v.pore_size_m * 1e3, 1.21, 0.015 * 1.21);
    EXPECT_NEAR(v.mean_pore_m3 * 1e9, 0.937, 0.03 * 0.937);
    // Eq. A2 from the measured V_F.
    EXPECT_NEAR(v.pore_size_m, std::cbrt(6.0 * (v.box_m3 - v.frame_m3) / (kPi * 360.0)), 1e-15);
  }
}

// Fig. 5(c): V_p near-normal. Skewness and excess kurtosis of the 360 cells lie near zero (their
// sampling error for 360 normal values is sqrt(6/360) = 0.13 and sqrt(24/360) = 0.26; allowed
// 4 of those), and ~68% of cells lie within one standard deviation (binomial error 2.5%;
// allowed 4 of those).
TEST(FrameGeometry, PoreVolumesAreNearNormal) {
  const Frame f = buildVoronoiFrame(FrameSpec{});
  const FrameVolumes v = measureFrameVolumes(f, 400000);
  double m2 = 0, m3 = 0, m4 = 0;
  for (double x : v.pore_m3) {
    const double d = x - v.mean_pore_m3;
    m2 += d * d;
    m3 += d * d * d;
    m4 += d * d * d * d;
  }
  const double n = static_cast<double>(v.pore_m3.size());
  m2 /= n;
  m3 /= n;
  m4 /= n;
  EXPECT_LT(std::abs(m3 / std::pow(m2, 1.5)), 4 * 0.13);
  EXPECT_LT(std::abs(m4 / (m2 * m2) - 3.0), 4 * 0.26);
  const double sd = std::sqrt(m2);
  double within = 0;
  for (double x : v.pore_m3) within += std::abs(x - v.mean_pore_m3) < sd;
  EXPECT_NEAR(within / n, 0.683, 4 * 0.025);
}

// The Monte Carlo against exact volumes: one isolated strut (two frusta) and one node sphere in
// a 1 mm box with one cell. Agreement within 4 standard errors.
TEST(FrameVolume, MonteCarloMatchesExactVolumes) {
  Frame f;
  f.hi_m = Vec3(1e-3, 1e-3, 1e-3);
  f.seeds_m = {Vec3(0.5e-3, 0.5e-3, 0.5e-3)};
  f.cell_volumes_m3 = {1e-9};
  f.struts = {{Vec3(0.1e-3, 0.3e-3, 0.3e-3), Vec3(0.9e-3, 0.3e-3, 0.7e-3), 0.1e-3, 0.06e-3}};
  f.nodes = {{Vec3(0.6e-3, 0.75e-3, 0.4e-3), 0.15e-3}};
  const double exact = f.struts[0].volume_m3() + 4.0 / 3.0 * kPi * std::pow(0.15e-3, 3);
  const FrameVolumes v = measureFrameVolumes(f, 2000000);
  EXPECT_NEAR(v.frame_m3, exact, 4.0 * v.frame_stderr_m3);
  EXPECT_LT(v.frame_stderr_m3, 0.01 * exact);  // the test has the power to see a 4% error
  EXPECT_NEAR(v.pore_m3[0], 1e-9 - v.frame_m3, 1e-18);
}

TEST(FrameGeometry, BadParametersAreRefusedWithAClearError) {
  FrameSpec s;
  s.box_m.y() = 2e-3;
  EXPECT_NE(expectInputError(s).find("at least three cells along y"), std::string::npos);
  s = FrameSpec{};
  s.spacing_x_m = 0.5e-3;
  EXPECT_NE(expectInputError(s).find("spacing along x must lie in [1, 1.5] mm"), std::string::npos);
  s = FrameSpec{};
  s.spacing_z_m = 2e-3;
  EXPECT_NE(expectInputError(s).find("spacing along z"), std::string::npos);
  s = FrameSpec{};
  s.mean_section_m2 = 0.2e-6;  // 0.5 mm thick struts in 1 mm cells
  EXPECT_NE(expectInputError(s).find("too thick"), std::string::npos);
  s = FrameSpec{};
  s.box_m.x() = std::nan("");
  EXPECT_NE(expectInputError(s).find("Lx must be a positive length"), std::string::npos);
  s = FrameSpec{};
  s.mid_to_end_area_ratio = 1.5;
  EXPECT_NE(expectInputError(s).find("S_min/S_max"), std::string::npos);
}

TEST(FrameMesh, StlAndVtkHoldEveryTriangle) {
  const Frame f = buildVoronoiFrame(FrameSpec{});
  const TriangleMesh m = frameSurface(f, 8);
  EXPECT_EQ(m.triangles.size(), f.struts.size() * 2 * 2 * 8 + f.nodes.size() * 128);
  const auto dir = std::filesystem::temp_directory_path() / ("poreflow_frame_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  writeStl(m, (dir / "f.stl").string());
  writeVtk(m, (dir / "f.vtk").string());
  std::ifstream stl(dir / "f.stl");
  std::string line;
  std::size_t facets = 0;
  while (std::getline(stl, line)) facets += line.rfind("facet normal", 0) == 0;
  EXPECT_EQ(facets, m.triangles.size());
  std::ifstream vtk(dir / "f.vtk");
  std::string header;
  std::getline(vtk, header);
  EXPECT_EQ(header, "# vtk DataFile Version 3.0");
  std::filesystem::remove_all(dir);
  EXPECT_THROW(writeStl(m, "/nonexistent-dir/f.stl"), std::runtime_error);
}

// The periodic-in-y frame: the cells still tile the box; no struts lie in the y faces; every
// strut ends at a node modulo Ly (struts that cross a y face continue on the other side, where
// their other cell is); nodes are listed once, inside [0, Ly).
TEST(FrameGeometry, PeriodicFrameIsPeriodicInY) {
  FrameSpec spec;
  spec.periodic_y = true;
  const Frame f = buildVoronoiFrame(spec);
  const double ly = spec.box_m.y();
  const double sum = std::accumulate(f.cell_volumes_m3.begin(), f.cell_volumes_m3.end(), 0.0);
  EXPECT_NEAR(sum, f.boxVolume_m3(), 1e-9 * f.boxVolume_m3());
  ASSERT_GT(f.strutCount(), 0u);
  std::vector<Vec3> nodes;
  for (std::size_t k = 0; k < f.nodeCount(); ++k) {
    nodes.push_back(f.nodes[k].centre_m);
    EXPECT_GE(f.nodes[k].centre_m.y(), 0.0);
    EXPECT_LT(f.nodes[k].centre_m.y(), ly);
  }
  auto atNodeModLy = [&](const Vec3& p) {
    for (const Vec3& q : nodes) {
      Vec3 d = p - q;
      d.y() -= ly * std::round(d.y() / ly);
      if (d.norm() < 1e-9) return true;
    }
    return false;
  };
  std::size_t crossing = 0;
  for (std::size_t k = 0; k < f.strutCount(); ++k) {
    const Strut& s = f.struts[k];
    EXPECT_TRUE(atNodeModLy(s.a_m) && atNodeModLy(s.b_m)) << "strut " << k;
    const bool in_face = (std::abs(s.a_m.y()) < 1e-12 && std::abs(s.b_m.y()) < 1e-12) ||
                         (std::abs(s.a_m.y() - ly) < 1e-12 && std::abs(s.b_m.y() - ly) < 1e-12);
    EXPECT_FALSE(in_face) << "strut " << k;
    crossing += s.a_m.y() < 0.0 || s.b_m.y() < 0.0 || s.a_m.y() > ly || s.b_m.y() > ly;
  }
  EXPECT_GT(crossing, 20u);  // ~ the 18 cells on a y face, each crossed by a few struts
  // The images of the parts near the faces follow the frame's parts.
  EXPECT_GT(f.struts.size(), f.strutCount());
  // D of the periodic frame lies near the paper's too (no y-face struts: V_F a little smaller).
  const FrameVolumes v = measureFrameVolumes(f, 400000);
  EXPECT_NEAR(v.pore_size_m * 1e3, 1.21, 0.015 * 1.21);
}

TEST(FrameGrid, FindsEveryPartASphereTouchesAndNothingFarAway) {
  FrameSpec spec;
  spec.box_m = Vec3(6e-3, 3e-3, 5e-3);
  spec.periodic_y = true;
  const Frame f = buildVoronoiFrame(spec);
  const double r = 0.15e-3;
  const FrameGrid grid(f, 0.25e-3, r);
  Rng rng(3);
  int touching = 0;
  for (int k = 0; k < 20000; ++k) {
    // Points in and well around the frame's box, above and below it too.
    const Vec3 c(rng.uniform(-1e-3, 7e-3), rng.uniform(-1e-3, 4e-3), rng.uniform(-2e-3, 8e-3));
    const auto struts = grid.strutsNear(c);
    const auto nodes = grid.nodesNear(c);
    for (std::size_t s = 0; s < f.struts.size(); ++s)
      if (touchStrut(f.struts[s], c, r)) {
        ++touching;
        EXPECT_NE(std::find(struts.begin(), struts.end(), s), struts.end()) << "strut " << s << " missed";
      }
    for (std::size_t n = 0; n < f.nodes.size(); ++n)
      if (touchNode(f.nodes[n], c, r)) {
        EXPECT_NE(std::find(nodes.begin(), nodes.end(), n), nodes.end());
      }
    // Beyond every part's reach the grid lists nothing (it used to list the edge cells' parts).
    if (c.z() > 5e-3 + 0.5e-3 || c.z() < -0.5e-3) {
      EXPECT_TRUE(struts.empty()) << c.transpose();
      EXPECT_TRUE(nodes.empty());
    }
  }
  EXPECT_GT(touching, 500);  // the check saw many contacts
}

// The Monte Carlo frame volume against the analytic volume of the struts less their overlaps, on
// a frame where the overlaps have closed forms: a cubic lattice (5 x 5 x 5 nodes, 1 mm apart) of
// straight struts of radius r with a node sphere of radius r at every vertex. A strut's end
// inside its node is a half ball; two perpendicular struts leaving a node overlap, outside its
// ball, in a quarter of Steinmetz's bicylinder less the ball's quarter, (16/3 - 4 pi/3) r^3 / 4;
// three mutually perpendicular ones, in an octant of the tricylinder less the ball's octant,
// (8 (2 - sqrt 2) - 4 pi/3) r^3 / 8 (inclusion-exclusion: pairs out, triples back in).
// The Voronoi frame's joints have no such closed form; there the test above holds the Monte
// Carlo V_F against the nominal S x L.
TEST(FrameVolume, MonteCarloVolumeOfALatticeFrameMatchesTheAnalyticVolume) {
  const double a = 1e-3, r = 0.0575e-3;  // r: the paper's mean section 0.0104 mm^2
  const int n = 5;
  Frame f;
  f.lo_m = Vec3::Zero();
  f.hi_m = Vec3::Constant(n * a);
  auto node = [&](int i, int j, int k) { return Vec3((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a); };
  std::vector<std::array<int, 3>> directions;  // per node: which axes carry a strut, + and -
  double pairs = 0, triples = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        f.nodes.push_back({node(i, j, k), r});
        f.seeds_m.push_back(node(i, j, k));
        f.cell_volumes_m3.push_back(a * a * a);
        if (i + 1 < n) f.struts.push_back({node(i, j, k), node(i + 1, j, k), r, r});
        if (j + 1 < n) f.struts.push_back({node(i, j, k), node(i, j + 1, k), r, r});
        if (k + 1 < n) f.struts.push_back({node(i, j, k), node(i, j, k + 1), r, r});
        // Half-struts at this node along each axis: c[axis] in {1, 2} (one or both senses).
        const int c[3] = {(i > 0) + (i + 1 < n), (j > 0) + (j + 1 < n), (k > 0) + (k + 1 < n)};
        pairs += c[0] * c[1] + c[1] * c[2] + c[0] * c[2];  // perpendicular pairs
        triples += c[0] * c[1] * c[2];                     // mutually perpendicular triples
      }
  const double pi = 3.14159265358979323846, r3 = r * r * r;
  const double pair_overlap = (16.0 / 3.0 - 4.0 * pi / 3.0) / 4.0 * r3;
  const double triple_overlap = (8.0 * (2.0 - std::sqrt(2.0)) - 4.0 * pi / 3.0) / 8.0 * r3;
  const double analytic = static_cast<double>(f.nodes.size()) * 4.0 / 3.0 * pi * r3 +
                          static_cast<double>(f.struts.size()) * (pi * r * r * a - 2.0 * (2.0 / 3.0) * pi * r3) -
                          pairs * pair_overlap + triples * triple_overlap;
  const FrameVolumes v = measureFrameVolumes(f, 16000000, 11);
  const double without_overlaps = analytic + pairs * pair_overlap - triples * triple_overlap;
  std::printf(
      "lattice frame: V_F Monte Carlo %.5f +- %.5f mm^3, analytic %.5f mm^3 (%.5f without the joints' overlaps)\n",
      1e9 * v.frame_m3, 1e9 * v.frame_stderr_m3, 1e9 * analytic, 1e9 * without_overlaps);
  // Within 3 standard errors; leaving out the overlaps would be several times that off (the
  // figures: docs/engine.md, "Contact with the frame", Tests).
  EXPECT_NEAR(v.frame_m3, analytic, 3.0 * v.frame_stderr_m3);
  EXPECT_GT(std::abs(without_overlaps - analytic), 5.0 * v.frame_stderr_m3);  // the test can tell
}
