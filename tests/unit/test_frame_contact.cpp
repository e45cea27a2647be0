// Contact of spheres with the frame (engine/core/frame/FrameContact.hpp, ForceLoop.cpp): the touch
// geometry against its closed forms, a sphere resting on a strut against Hertz with the chosen
// radius, a drop on a strut against the same drop on a plane, and the tangential history across
// a junction.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/frame/FrameContact.hpp"
#include "engine/frame/VoronoiFrame.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::frame;

namespace {

// The engine checkpoint's magic: its first eight bytes (Checkpoint.cpp).
constexpr ContainerMagic kEngineMagic = {'P', 'F', 'C', 'K', 'P', 'T', '\0', '\n'};

constexpr double kR = 1.5e-4;     // particle radius, dp = 0.3 mm
constexpr double kRho = 0.06e-3;  // straight strut radius
constexpr double kDt = 2.32e-6;

SimulationConfig openBox() {
  SimulationConfig c;
  c.materials = {Material{}};
  c.box.hi_m = Vec3(4e-3, 3e-3, 3e-3);
  c.box.boundary = {Boundary::Open, Boundary::Open, Boundary::Open};
  c.dt_s = kDt;
  return c;
}

/// Two straight struts along x at (y, z) = (1.5, 1) mm, meeting at x = 2 mm, with nodes.
std::shared_ptr<Frame> ridge() {
  auto f = std::make_shared<Frame>();
  f->hi_m = Vec3(4e-3, 3e-3, 3e-3);
  const Vec3 a(0.5e-3, 1.5e-3, 1e-3), m(2e-3, 1.5e-3, 1e-3), b(3.5e-3, 1.5e-3, 1e-3);
  f->struts = {{a, m, kRho, kRho}, {m, b, kRho, kRho}};
  f->nodes = {{a, kRho}, {m, kRho}, {b, kRho}};
  return f;
}

}  // namespace

TEST(FrameContact, TouchGeometryMatchesClosedForms) {
  const Strut s{Vec3::Zero(), Vec3(1e-3, 0, 0), kRho, kRho};
  const double gap = 0.01e-3;  // centre at rho + r - gap from the axis
  const auto t = touchStrut(s, Vec3(0.4e-3, 0, kRho + kR - gap), kR);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->overlap_m, gap, 1e-15);
  EXPECT_NEAR(t->normal.z(), 1.0, 1e-12);
  const double across = 1.0 / (1.0 / kR + 1.0 / kRho);
  EXPECT_NEAR(t->reduced_radius_m, std::sqrt(across * kR), 1e-15);
  // Beyond the end planes the strut is not the surface (the node is).
  EXPECT_FALSE(touchStrut(s, Vec3(-0.01e-3, 0, kRho + kR - gap), kR).has_value());
  EXPECT_FALSE(touchStrut(s, Vec3(0.4e-3, 0, kRho + kR + gap), kR).has_value());
  // A tapered strut: at the middle the radius is r_mid.
  const Strut taper{Vec3::Zero(), Vec3(1e-3, 0, 0), 0.065e-3, 0.05e-3};
  const auto m = touchStrut(taper, Vec3(0.5e-3, 0.05e-3 + kR - gap, 0), kR);
  ASSERT_TRUE(m.has_value());
  // At the waist the nearest point lies on a cone's generator, tilted by alpha from the axis:
  // the distance to the surface is (rho - r_mid) cos(alpha).
  const double cos_alpha = 0.5e-3 / std::hypot(0.5e-3, 0.015e-3);
  EXPECT_NEAR(m->overlap_m, kR - (kR - gap) * cos_alpha, 1e-15);
  // A centre inside the strut is always touched (a blow-up found it: near the waist both cones'
  // projections miss their segments and the waist circle is the nearest surface). Scanned along
  // the axis at 0.4 r_mid from it, the overlap is r + (the depth below the surface), which
  // never exceeds r + r_mid and, at the waist, is r + 0.6 r_mid exactly.
  for (double x = 0.07e-3; x < 0.93e-3; x += 0.0005e-3) {
    const auto in = touchStrut(taper, Vec3(x, 0.4 * 0.05e-3, 0), kR);
    ASSERT_TRUE(in.has_value()) << "x = " << x;
    EXPECT_GT(in->overlap_m, kR);
    EXPECT_LT(in->overlap_m, kR + 0.065e-3);
    EXPECT_GT(in->normal.y(), 0.99);  // outwards, nearly radial
  }
  const auto waist = touchStrut(taper, Vec3(0.5e-3 + 1e-9, 0.4 * 0.05e-3, 0), kR);
  ASSERT_TRUE(waist.has_value());
  EXPECT_NEAR(waist->overlap_m, kR + 0.6 * 0.05e-3, 1e-12);
  const auto node = touchNode({Vec3::Zero(), kRho}, Vec3(0, 0, kRho + kR - gap), kR);
  ASSERT_TRUE(node.has_value());
  EXPECT_NEAR(node->overlap_m, gap, 1e-15);
  EXPECT_NEAR(node->reduced_radius_m, kR * kRho / (kR + kRho), 1e-18);
}

// Without node spheres (frame_nodes false) a strut is closed by flat discs in its end planes:
// beyond an end, the face (distance along the axis) or the rim (distance to the circle of
// radius r_end), with the sphere's radius as the Hertz radius; between the end planes, the
// lateral surface as before, except for a centre inside the strut nearer an end plane than the
// side, which is pushed out through that end.
TEST(FrameContact, ClosedStrutEndsMatchClosedForms) {
  const Strut s{Vec3::Zero(), Vec3(1e-3, 0, 0), kRho, kRho};
  const double gap = 0.01e-3;
  const auto face = touchClosedStrut(s, Vec3(-(kR - gap), 0.3 * kRho, 0), kR);
  ASSERT_TRUE(face.has_value());
  EXPECT_FALSE(touchStrut(s, Vec3(-(kR - gap), 0.3 * kRho, 0), kR).has_value());  // the open end
  EXPECT_NEAR(face->overlap_m, gap, 1e-15);
  EXPECT_NEAR(face->normal.x(), -1.0, 1e-12);
  EXPECT_EQ(face->reduced_radius_m, kR);
  const auto far_face = touchClosedStrut(s, Vec3(1e-3 + kR - gap, 0, -0.2 * kRho), kR);
  ASSERT_TRUE(far_face.has_value());
  EXPECT_NEAR(far_face->overlap_m, gap, 1e-15);
  EXPECT_NEAR(far_face->normal.x(), 1.0, 1e-12);
  const double d = (kR - gap) / std::sqrt(2.0);  // as far beyond the plane as outside the rim
  const auto rim = touchClosedStrut(s, Vec3(-d, 0, kRho + d), kR);
  ASSERT_TRUE(rim.has_value());
  EXPECT_NEAR(rim->overlap_m, gap, 1e-15);
  EXPECT_NEAR(rim->normal.x(), -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(rim->normal.z(), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(rim->reduced_radius_m, kR);
  EXPECT_FALSE(touchClosedStrut(s, Vec3(-(kR + gap), 0, 0), kR).has_value());
  EXPECT_FALSE(touchClosedStrut(s, Vec3(-d - gap, 0, kRho + d + gap), kR).has_value());
  const Vec3 beside(0.4e-3, 0, kRho + kR - gap);
  const auto side = touchClosedStrut(s, beside, kR), open = touchStrut(s, beside, kR);
  ASSERT_TRUE(side.has_value() && open.has_value());
  EXPECT_EQ(side->overlap_m, open->overlap_m);
  EXPECT_EQ(side->normal, open->normal);
  // 0.01 mm inside the end plane, 0.7 r_end below the side: out through the end.
  const auto in = touchClosedStrut(s, Vec3(0.01e-3, 0.3 * kRho, 0), kR);
  ASSERT_TRUE(in.has_value());
  EXPECT_NEAR(in->overlap_m, kR + 0.01e-3, 1e-15);
  EXPECT_NEAR(in->normal.x(), -1.0, 1e-12);
  // On the axis the side has no normal (touchStrut gives none), the end's face does.
  const auto on_axis = touchClosedStrut(s, Vec3(1e-3 - 0.01e-3, 0, 0), kR);
  ASSERT_TRUE(on_axis.has_value());
  EXPECT_NEAR(on_axis->overlap_m, kR + 0.01e-3, 1e-15);
  EXPECT_NEAR(on_axis->normal.x(), 1.0, 1e-12);
  EXPECT_FALSE(touchClosedStrut(s, Vec3(0.5e-3, 0, 0), kR).has_value());  // mid-strut: none
}

// A sphere dropped on the axis of an upright strut's top end, with the nodes switched off: the
// end's disc holds it at the flat face's Hertz overlap (R = r), to 0.5% as on a strut's side
// below. With the ends open (before the discs) it fell through: on the axis no part touched it.
TEST(FrameContact, WithoutNodesASphereRestsOnAStrutsEndDisc) {
  ThreadPool pool(1);
  SimulationConfig config = openBox();
  config.materials[0].restitution = 0.3;
  config.model.frame_nodes = false;
  Simulation sim(config, pool);
  auto upright = std::make_shared<Frame>();
  upright->hi_m = config.box.hi_m;
  const Vec3 a(2e-3, 1.5e-3, 0.5e-3), b(2e-3, 1.5e-3, 1e-3);
  upright->struts = {{a, b, kRho, kRho}};
  upright->nodes = {{a, kRho}, {b, kRho}};
  sim.setFrame(upright, 0);
  sim.addParticle(Vec3(b.x(), b.y(), b.z() + kR + 1e-6), Vec3::Zero(), Vec3::Zero(), kR, 0);
  sim.run(40000);
  const auto& p = sim.particles();
  ASSERT_EQ(sim.frameContactCount(0), 1);
  EXPECT_LT(std::abs(p.vz[0]), 1e-6);
  const double overlap = b.z() + kR - p.z[0];
  const PairProperties pp = PairTable(config.materials)(0, 0);
  const double expected = std::pow(3.0 * p.mass[0] * 9.81 / (4.0 * pp.effective_modulus_Pa * std::sqrt(kR)), 2.0 / 3.0);
  EXPECT_NEAR(overlap, expected, 0.005 * expected);
}

// At rest on a strut the sphere's weight m g balances 4/3 E* sqrt(R_e) delta^(3/2): delta
// within 0.5% of (3 m g / (4 E* sqrt(R_e)))^(2/3) once the bounce has died out (e = 0.3).
TEST(FrameContact, SphereRestingOnAStrutHasTheHertzOverlapOfItsRadius) {
  ThreadPool pool(1);
  SimulationConfig config = openBox();
  config.materials[0].restitution = 0.3;
  Simulation sim(config, pool);
  sim.setFrame(ridge(), 0);
  sim.addParticle(Vec3(1.2e-3, 1.5e-3, 1e-3 + kRho + kR + 1e-6), Vec3::Zero(), Vec3::Zero(), kR, 0);
  sim.run(40000);
  const auto& p = sim.particles();
  ASSERT_EQ(sim.frameContactCount(0), 1);
  EXPECT_LT(std::abs(p.vz[0]), 1e-6);
  const double overlap = 1e-3 + kRho + kR - p.z[0];
  const PairProperties pp = PairTable(config.materials)(0, 0);
  const double r_e = std::sqrt(kR / (1.0 + kR / kRho) * kR);
  const double expected =
      std::pow(3.0 * p.mass[0] * 9.81 / (4.0 * pp.effective_modulus_Pa * std::sqrt(r_e)), 2.0 / 3.0);
  EXPECT_NEAR(overlap, expected, 0.005 * expected);
}

// In this law the restitution depends on e alone, not on the contact's radius or stiffness
// (the dashpot scales as sqrt(k_n m*)): an impact on a strut rebounds as one on a plane. Without
// gravity, at 0.5 m/s, with dt = 0.29 us for ~120 steps per contact, where the time
// discretisation of the two contacts (of different durations) costs under 0.3%: allowed 0.5%.
// The law's realised restitution for e = 0.6 is close to 0.6 (docs/validation.md, the table of
// realised restitution): allowed 0.01.
TEST(FrameContact, DropOnAStrutReboundsAsOnAPlane) {
  auto rebound = [](bool on_strut) {
    ThreadPool pool(1);
    SimulationConfig config = openBox();
    config.gravity_m_per_s2 = Vec3::Zero();
    config.dt_s = kDt / 8;
    if (!on_strut) {
      Wall floor;
      floor.name = "floor";
      floor.point_m = Vec3(0, 0, 1e-3 + kRho);
      config.walls = {floor};
    }
    Simulation sim(config, pool);
    if (on_strut) sim.setFrame(ridge(), 0);
    sim.addParticle(Vec3(1.2e-3, 1.5e-3, 1e-3 + kRho + kR + 2e-6), Vec3(0, 0, -0.5), Vec3::Zero(), kR, 0);
    sim.run(16000);  // 4.6 ms: contact and rebound, now in free flight
    return sim.particles().vz[0] / 0.5;
  };
  const double e_strut = rebound(true), e_plane = rebound(false);
  EXPECT_NEAR(e_strut, 0.6, 0.01);
  EXPECT_NEAR(e_strut, e_plane, 0.005 * e_plane);
}

// A sphere rolling along the ridge over the joint of two struts: its contact passes from strut
// 0 over the node onto strut 1, and the tangential spring goes with it. A spring restarted from
// zero would drop the tangential force for several steps; here the force changes from step to
// step no more than along a plain strut.
TEST(FrameContact, TangentialHistoryCarriesAcrossAJunction) {
  auto maxJump = [](double x0) {
    ThreadPool pool(1);
    SimulationConfig config = openBox();
    config.gravity_m_per_s2 = Vec3(2.0, 0.0, -9.81);  // pulls it along the ridge
    Simulation sim(config, pool);
    sim.setFrame(ridge(), 0);
    sim.addParticle(Vec3(x0, 1.5e-3, 1e-3 + kRho + kR - 1e-7), Vec3::Zero(), Vec3::Zero(), kR, 0);
    sim.run(500);  // settled onto the strut, rolling
    double jump = 0.0, prev = sim.particles().fx[0], sum = 0.0;
    int steps = 0;
    while (sim.particles().x[0] < x0 + 0.3e-3 && steps < 100000) {
      sim.step();
      jump = std::max(jump, std::abs(sim.particles().fx[0] - prev));
      prev = sim.particles().fx[0];
      sum += std::abs(prev);
      ++steps;
    }
    EXPECT_LT(steps, 100000);
    return std::make_pair(jump, sum / steps);
  };
  const auto [across_joint, mean_force] = maxJump(1.85e-3);  // crosses x = 2 mm
  const auto [plain, plain_force] = maxJump(0.9e-3);         // stays on strut 0
  EXPECT_GT(mean_force, 0.0);
  EXPECT_LT(across_joint, 2.0 * plain + 0.05 * mean_force);
}

TEST(FrameContact, OrificePlateFacesAndRim) {
  const OrificePlate plate{Vec3(1e-3, 1e-3, 0.0), 0.6e-3, 0.1e-3};  // D_o 0.6 mm, t 0.1 mm
  const double gap = 0.01e-3;
  // Over the top face, far from the hole.
  const auto top = touchPlate(plate, Vec3(2e-3, 1e-3, kR - gap), kR);
  ASSERT_TRUE(top.has_value());
  EXPECT_NEAR(top->overlap_m, gap, 1e-15);
  EXPECT_EQ(top->normal, Vec3(0, 0, 1));
  EXPECT_NEAR(top->reduced_radius_m, kR, 1e-18);
  // Under the bottom face.
  const auto bottom = touchPlate(plate, Vec3(2e-3, 1e-3, -0.1e-3 - kR + gap), kR);
  ASSERT_TRUE(bottom.has_value());
  EXPECT_EQ(bottom->normal, Vec3(0, 0, -1));
  // In the hole at mid-thickness, against the rim tube (centre circle at D_o/2 + t/2).
  const double rim = 0.3e-3 + 0.05e-3;
  const auto edge = touchPlate(plate, Vec3(1e-3 + rim - 0.05e-3 - kR + gap, 1e-3, -0.05e-3), kR);
  ASSERT_TRUE(edge.has_value());
  EXPECT_NEAR(edge->overlap_m, gap, 1e-15);
  EXPECT_NEAR(edge->normal.x(), -1.0, 1e-12);
  // Through the middle of the hole a small sphere touches nothing.
  EXPECT_FALSE(touchPlate(plate, Vec3(1e-3, 1e-3, -0.05e-3), 0.2e-3).has_value());
}

// A run with a frame checkpointed halfway and restored (at one and at two threads) continues
// bitwise as the unbroken run: the frame, its parts and every contact's history are stored.
TEST(FrameContact, CheckpointWithAFrameContinuesBitwise) {
  FrameSpec spec;
  spec.box_m = Vec3(6e-3, 3e-3, 4e-3);
  spec.periodic_y = true;  // the box is periodic in y
  auto frame = std::make_shared<Frame>(buildVoronoiFrame(spec));
  auto state = [](const Simulation& s) {
    std::vector<double> v;
    const auto& p = s.particles();
    for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz})
      v.insert(v.end(), a->begin(), a->end());
    return v;
  };
  ThreadPool one(1), two(2);
  SimulationConfig c;
  c.materials = {Material{}};
  c.box.lo_m = Vec3(0, 0, -1e-3);
  c.box.hi_m = Vec3(6e-3, 3e-3, 6e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Walls};
  c.dt_s = kDt / 2;
  Simulation sim(c, one);
  sim.setFrame(frame, 0);
  InsertionSpec ins;
  ins.count = 150;
  ins.radius_m = 0.1e-3;
  ins.region_lo_m = Vec3(0, 0, 4.2e-3);  // above the frame
  ins.region_hi_m = Vec3(6e-3, 3e-3, 6e-3);
  insertRandom(sim, ins);
  for (double& vz : sim.mutableParticles().vz) vz = -0.5;  // thrown down into the frame
  sim.run(6000);
  int touching = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    touching += sim.frameContactCount(static_cast<ParticleIndex>(i));
  EXPECT_GT(touching, 0);  // the checkpoint holds frame contacts with history
  const std::string bytes = checkpointBytes(sim);
  sim.run(3000);
  for (ThreadPool* pool : {&one, &two}) {
    auto restored = restoreFromBytes(bytes, *pool);
    ASSERT_NE(restored->frame(), nullptr);
    restored->run(3000);
    EXPECT_EQ(state(sim), state(*restored)) << pool->threads() << " threads";
  }
  // A non-periodic frame in a box periodic in y is refused.
  spec.periodic_y = false;
  Simulation other(c, one);
  EXPECT_THROW(other.setFrame(std::make_shared<Frame>(buildVoronoiFrame(spec)), 0), InputError);
  // A damaged frame section is refused by name, also when the damage came with a valid
  // checksum (a bug in a writer, not a bad disk): the first strut's end radius made negative,
  // then the checksum recomputed, so that the reader gets as far as the frame section.
  const Container container = unpackContainer(bytes, kEngineMagic, "test");
  std::string payload(container.payload);
  const Strut& first = frame->struts.front();
  std::string ends;
  for (const Vec3* v : {&first.a_m, &first.b_m})
    for (int k = 0; k < 3; ++k) ends.append(reinterpret_cast<const char*>(&(*v)[k]), sizeof(double));
  const std::size_t at = payload.find(ends);
  ASSERT_NE(at, std::string::npos);
  const double negative = -first.end_radius_m;
  payload.replace(at + ends.size(), sizeof negative, reinterpret_cast<const char*>(&negative), sizeof negative);
  try {
    restoreFromBytes(packContainer(kEngineMagic, container.version, payload), one, "damaged.ckpt");
    ADD_FAILURE() << "a frame strut with a negative radius was accepted";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("damaged.ckpt: frame strut 0 has"), std::string::npos) << e.what();
  }
}

TEST(FrameContact, RandomInsertionKeepsClearOfTheFrame) {
  FrameSpec spec;
  spec.box_m = Vec3(6e-3, 3e-3, 4e-3);
  spec.periodic_y = true;
  auto frame = std::make_shared<Frame>(buildVoronoiFrame(spec));
  frame->plates = {{Vec3(3e-3, 1.5e-3, 0.5e-3), 1.2e-3, 0.1e-3}};  // and a plate across it
  ThreadPool pool(1);
  SimulationConfig c;
  c.materials = {Material{}};
  c.box.hi_m = Vec3(6e-3, 3e-3, 4e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Walls};
  c.dt_s = kDt;
  Simulation sim(c, pool);
  sim.setFrame(frame, 0);
  InsertionSpec ins;
  ins.count = 300;
  ins.radius_m = kR;
  ins.region_lo_m = Vec3::Zero();
  ins.region_hi_m = c.box.hi_m;  // all of it inside the frame
  insertRandom(sim, ins);
  // Brute force over every part, images included: no sphere overlaps any of them. Inserted
  // blind, a third of these spheres would start inside a strut (checked below).
  auto overlapsAny = [&](const Vec3& q) {
    for (const Strut& s : frame->struts)
      if (touchStrut(s, q, kR)) return true;
    for (const FrameNode& n : frame->nodes)
      if (touchNode(n, q, kR)) return true;
    return touchPlate(frame->plates[0], q, kR).has_value();
  };
  const auto& p = sim.particles();
  ASSERT_EQ(p.size(), 300u);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_FALSE(overlapsAny(p.position(static_cast<ParticleIndex>(i)))) << i;
  Rng rng(7);
  int blind = 0;
  for (int k = 0; k < 300; ++k)
    blind += overlapsAny(Vec3(rng.uniform(kR, 6e-3 - kR), rng.uniform(0, 3e-3), rng.uniform(kR, 4e-3 - kR)));
  EXPECT_GT(blind, 30);  // the check above could fail
}

// A periodic frame (y, Ly = 3 mm): a ridge of two struts along y, [0, 1.5] and [1.5, 3] mm,
// nodes at y = 0 and 1.5 mm, and the images VoronoiFrame.cpp would add within reach of a y face
// (strut 0 at +Ly, strut 1 at -Ly, node 0 at +Ly). A sphere rolling along the ridge crosses the
// joint at y = 1.5 mm inside the box, or the one at y = 3 mm = 0 across the periodic face, where
// it touches image parts before its centre wraps and the frame's own parts after it (the part
// index changes, so the 30-degree rule carries the tangential history). The two joints are the
// same geometry, so the two runs, started 0.4 mm before their joint, must agree to rounding: the
// speed to 1e-9 and the spin to 1e-9 over the crossing. A history reset at the wrap leaves the
// contact without its spring for a step and shows as a jump of ~1e-3 in the rolling speed.
TEST(FrameContact, RollingAcrossThePeriodicFaceMatchesRollingAcrossAnInnerJoint) {
  constexpr double kLy = 3e-3, kX = 2e-3, kZ = 1e-3;
  auto frame = std::make_shared<Frame>();
  frame->hi_m = Vec3(4e-3, kLy, 3e-3);
  frame->periodic_y = true;
  const Vec3 a(kX, 0, kZ), m(kX, 1.5e-3, kZ), b(kX, kLy, kZ), ly(0, kLy, 0);
  frame->struts = {{a, m, kRho, kRho}, {m, b, kRho, kRho}, {a + ly, m + ly, kRho, kRho}, {m - ly, b - ly, kRho, kRho}};
  frame->nodes = {{a, kRho}, {m, kRho}, {a + ly, kRho}};
  frame->frame_struts = 2;
  frame->frame_nodes = 2;
  // The reference: one plain strut along y, no joint, no periodic face.
  auto plain = std::make_shared<Frame>();
  plain->hi_m = frame->hi_m;
  plain->struts = {{Vec3(kX, 0.2e-3, kZ), Vec3(kX, 2.9e-3, kZ), kRho, kRho}};
  auto roll = [&](std::shared_ptr<Frame> on, double y0) {
    ThreadPool pool(1);
    SimulationConfig config = openBox();
    config.box.hi_m = on->hi_m;
    config.box.boundary = {Boundary::Open, on->periodic_y ? Boundary::Periodic : Boundary::Open, Boundary::Open};
    config.materials[0].rolling_friction = 0.1;
    config.gravity_m_per_s2 = Vec3(0.0, 3.0, -9.81);  // pulls it along the ridge, towards +y
    Simulation sim(config, pool);
    sim.setFrame(on, 0);
    sim.addParticle(Vec3(kX, y0, kZ + kRho + kR - 1e-7), Vec3::Zero(), Vec3::Zero(), kR, 0);
    std::vector<double> vy, wx, travelled;
    double y_prev = y0, path = 0;
    for (int s = 0; s < 30000 && path < 0.7e-3; ++s) {
      sim.step();
      const auto& p = sim.particles();
      double dy = p.y[0] - y_prev;
      if (dy < -0.5 * kLy) dy += kLy;  // the centre wrapped
      path += dy;
      y_prev = p.y[0];
      vy.push_back(p.vy[0]);
      wx.push_back(p.wx[0]);
      travelled.push_back(path);
    }
    return std::make_tuple(vy, wx, travelled);
  };
  const auto [vy_wrap, wx_wrap, path_wrap] = roll(frame, 2.6e-3);     // crosses y = 3 mm = 0
  const auto [vy_inner, wx_inner, path_inner] = roll(frame, 1.1e-3);  // crosses y = 1.5 mm
  const auto [vy_plain, wx_plain, path_plain] = roll(plain, 1.1e-3);  // no joint at all
  ASSERT_EQ(vy_wrap.size(), vy_inner.size());
  ASSERT_EQ(vy_wrap.size(), vy_plain.size());
  ASSERT_GT(path_wrap.back(), 0.65e-3) << "the sphere must have rolled over its joint";
  auto largest = [](const std::vector<double>& u, const std::vector<double>& w) {
    double d = 0;
    for (std::size_t k = 0; k < u.size(); ++k) d = std::max(d, std::abs(u[k] - w[k]));
    return d;
  };
  const double v_end = std::abs(vy_plain.back()), w_end = std::abs(wx_plain.back());
  std::printf(
      "over %zu steps: speed %.3e m/s, spin %.3e rad/s at the end; largest difference from the inner joint "
      "%.2e m/s, %.2e rad/s, from the plain strut %.2e m/s, %.2e rad/s\n",
      vy_wrap.size(), v_end, w_end, largest(vy_wrap, vy_inner), largest(wx_wrap, wx_inner), largest(vy_wrap, vy_plain),
      largest(wx_wrap, wx_plain));
  ASSERT_GT(v_end, 0.0);
  EXPECT_LT(largest(vy_wrap, vy_inner), 1e-9 * v_end);
  EXPECT_LT(largest(wx_wrap, wx_inner), 1e-9 * w_end);
  EXPECT_LT(largest(vy_wrap, vy_plain), 1e-6 * v_end);
  EXPECT_LT(largest(wx_wrap, wx_plain), 1e-6 * w_end);
}

// A sphere near the y = 0 face meets the periodic image of a strut that lies just inside the
// y = Ly face: dropped off-centre onto it (0.05 mm aside), it lands, rolls off its side and keeps
// going. The same strut and drop in the middle of an open box give the same motion, to rounding
// (positions differ by Ly in y): largest differences 1e-9 of the speed. Without the image the
// sphere would fall through.
TEST(FrameContact, ASphereAtOneFaceMeetsTheImageOfAStrutAtTheOther) {
  constexpr double kLy = 3e-3, kZ = 1e-3;
  auto drop = [&](bool periodic) {
    const double y_strut = periodic ? kLy - 0.03e-3 : 1.47e-3, y_sphere = periodic ? 0.02e-3 : 1.52e-3;
    auto f = std::make_shared<Frame>();
    f->hi_m = Vec3(4e-3, kLy, 3e-3);
    f->periodic_y = periodic;
    const Vec3 a(0.5e-3, y_strut, kZ), b(3.5e-3, y_strut, kZ);
    f->struts = {{a, b, kRho, kRho}};
    if (periodic) {  // as VoronoiFrame.cpp adds it: within reach of the y = Ly face, an image at -Ly
      f->struts.push_back({a - Vec3(0, kLy, 0), b - Vec3(0, kLy, 0), kRho, kRho});
      f->frame_struts = 1;
    }
    ThreadPool pool(1);
    SimulationConfig config = openBox();
    config.box.hi_m = f->hi_m;
    config.box.boundary = {Boundary::Open, periodic ? Boundary::Periodic : Boundary::Open, Boundary::Open};
    Simulation sim(config, pool);
    sim.setFrame(f, 0);
    sim.addParticle(Vec3(2e-3, y_sphere, kZ + kRho + kR + 5e-6), Vec3::Zero(), Vec3::Zero(), kR, 0);
    std::vector<double> vy, vz, y;
    for (int s = 0; s < 8000; ++s) {
      sim.step();
      const auto& p = sim.particles();
      vy.push_back(p.vy[0]);
      vz.push_back(p.vz[0]);
      y.push_back(p.y[0] - y_sphere);
    }
    return std::make_tuple(vy, vz, y);
  };
  const auto [vy_p, vz_p, y_p] = drop(true);
  const auto [vy_o, vz_o, y_o] = drop(false);
  double dv = 0, v_max = 0;
  for (std::size_t k = 0; k < vy_p.size(); ++k) {
    dv = std::max({dv, std::abs(vy_p[k] - vy_o[k]), std::abs(vz_p[k] - vz_o[k])});
    v_max = std::max(v_max, std::hypot(vy_o[k], vz_o[k]));
  }
  std::printf("moved %.3e m along y after the touch (open box %.3e m), largest velocity difference %.2e of %.2e m/s\n",
              y_p.back(), y_o.back(), dv, v_max);
  EXPECT_GT(vy_o.back(), 0.01) << "the strut pushed the sphere off towards +y";
  EXPECT_LT(dv, 1e-9 * v_max);
}
