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

constexpr double kR = 1.5e-4;       // particle radius, dp = 0.3 mm
constexpr double kRho = 0.06e-3;    // straight strut radius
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
  const double expected = std::pow(3.0 * p.mass[0] * 9.81 / (4.0 * pp.effective_modulus_Pa * std::sqrt(r_e)), 2.0 / 3.0);
  EXPECT_NEAR(overlap, expected, 0.005 * expected);
}

// In this law the restitution depends on e alone, not on the contact's radius or stiffness
// (the dashpot scales as sqrt(k_n m*)): an impact on a strut rebounds as one on a plane. Without
// gravity, at 0.5 m/s, with dt = 0.29 us for ~120 steps per contact, where the time
// discretisation of the two contacts (of different durations) costs under 0.3%: allowed 0.5%.
// The law's realised restitution for e = 0.6 is 0.599 (README validation table): allowed 0.01.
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
  for (std::size_t i = 0; i < sim.particles().size(); ++i) touching += sim.frameContactCount(static_cast<ParticleIndex>(i));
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
