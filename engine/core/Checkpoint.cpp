#include "engine/core/Checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>

#include "engine/core/Archive.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Fnv1a.hpp"

namespace poreflow::engine {

namespace {

constexpr char kMagic[8] = {'P', 'F', 'C', 'K', 'P', 'T', '\0', '\n'};

std::uint64_t fnv1a(const char* data, std::size_t n) { return fnv1a64(std::string_view(data, n)); }
bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
bool positive(double x) { return std::isfinite(x) && x > 0.0; }

// --- The checkpoint's one description: each field named once, for the writer and the reader.
// The order is the file's (version 3; 2 added the frame section, 3 the model switches). ---

void describeConfig(Archive& ar, SimulationConfig& c) {
  ar.sequence("materials", c.materials, sizeof(std::uint64_t) + 6 * sizeof(double), [&](Material& m) {
    ar.str("material name", m.name);
    for (double* v : {&m.youngs_modulus_Pa, &m.poisson_ratio, &m.density_kg_m3, &m.restitution, &m.sliding_friction,
                      &m.rolling_friction})
      ar.pod("material", *v);
  });
  ar.vec3("box", c.box.lo_m);
  ar.vec3("box", c.box.hi_m);
  for (auto& b : c.box.boundary) ar.choice("box boundary", b, 2);
  ar.pod("box", c.box.wall_material);
  ar.sequence("walls", c.walls, sizeof(std::uint64_t) + 9 * sizeof(double) + sizeof(MaterialIndex), [&](Wall& w) {
    ar.str("wall name", w.name);
    ar.vec3("wall", w.point_m);
    ar.vec3("wall", w.normal);
    ar.vec3("wall", w.velocity_m_per_s);
    ar.pod("wall", w.material);
  });
  ar.vec3("gravity", c.gravity_m_per_s2);
  ar.pod("dt", c.dt_s);
  ar.flag("model", c.model.tensile_normal_force);
  ar.flag("model", c.model.tangential_dashpot);
  if (ar.version() >= 3) {  // LIGGGHTS's choices
    ar.choice("model", c.model.coulomb_cap, 1);
    ar.choice("model", c.model.rolling_normal_force, 1);
    ar.flag("model", c.model.rolling_guard);
    ar.flag("model", c.model.rolling_resists_twist);
    ar.choice("model", c.model.frame_contact_radius, 1);
    ar.flag("model", c.model.frame_nodes);
  }
  ar.pod("skin", c.skin_m);
  ar.pod("max_overlap_fraction", c.max_overlap_fraction);
  ar.pod("seed", c.seed);
}

void checkConfig(const Archive& ar, const SimulationConfig& c) {
  try {
    c.validate();
  } catch (const InputError& e) {
    ar.fail(std::string("invalid configuration: ") + e.what());
  }
}

void describeParticles(Archive& ar, ParticleStore& p, std::size_t materials) {
  p.forEachArray([&](auto& a) { ar.array("particles", a); });
  bool same_length = true;
  p.forEachArray([&](const auto& a) { same_length &= a.size() == p.size(); });
  ar.require(same_length, "particle arrays differ in length");
  for (auto m : p.material) ar.require(m < materials, "particle material index out of range");
}

/// The reader's check of part k, its message formatted only when it fails (it runs per part).
void requirePart(const Archive& ar, bool ok, const char* kind, std::ptrdiff_t k, const char* problem) {
  if (!ok && ar.reading()) ar.fail(std::string(kind) + " " + std::to_string(k) + " " + problem);
}

void describeFrameParts(Archive& ar, frame::Frame& f) {
  ar.vec3("frame box", f.lo_m);
  ar.vec3("frame box", f.hi_m);
  ar.flag("frame", f.periodic_y);
  std::uint64_t struts = f.strutCount(), nodes = f.nodeCount();
  ar.pod("frame", struts);
  ar.pod("frame", nodes);
  f.frame_struts = struts;
  f.frame_nodes = nodes;
  ar.sequence("frame struts", f.struts, 8 * sizeof(double), [&](frame::Strut& st) {
    ar.vec3("frame strut", st.a_m);
    ar.vec3("frame strut", st.b_m);
    ar.pod("frame strut", st.end_radius_m);
    ar.pod("frame strut", st.mid_radius_m);
    requirePart(ar, finite(st.a_m) && finite(st.b_m) && positive(st.end_radius_m) && positive(st.mid_radius_m),
                "frame strut", &st - f.struts.data(), "has a non-finite end or a radius that is not positive");
  });
  ar.sequence("frame nodes", f.nodes, 4 * sizeof(double), [&](frame::FrameNode& nd) {
    ar.vec3("frame node", nd.centre_m);
    ar.pod("frame node", nd.radius_m);
    requirePart(ar, finite(nd.centre_m) && positive(nd.radius_m), "frame node", &nd - f.nodes.data(),
                "has a non-finite centre or a radius that is not positive");
  });
  ar.sequence("frame plates", f.plates, 5 * sizeof(double), [&](frame::OrificePlate& pl) {
    ar.vec3("frame plate", pl.centre_m);
    ar.pod("frame plate", pl.hole_diameter_m);
    ar.pod("frame plate", pl.thickness_m);
    requirePart(ar, finite(pl.centre_m) && positive(pl.hole_diameter_m) && positive(pl.thickness_m), "frame plate",
                &pl - f.plates.data(), "has a non-finite centre or a size that is not positive");
  });
}

}  // namespace

/// The whole checkpoint, one description for both directions.
struct CheckpointCodec {
  static void describe(Archive& ar, SimulationConfig& c, ParticleStore& p, Simulation::DynamicState& s) {
    ar.section("configuration");
    describeConfig(ar, c);
    if (ar.reading()) checkConfig(ar, c);  // before the sizes that follow from it are trusted
    ar.section("rng");
    for (auto& v : s.rng) ar.pod("rng", v);
    ar.section("clock");
    ar.pod("time", s.time_s);
    ar.pod("step", s.step);
    ar.pod("rebuilds", s.rebuilds);
    ar.pod("next_id", s.next_id);
    ar.pod("skin", s.skin_m);
    ar.flag("forces_valid", s.forces_valid);
    ar.section("particles");
    describeParticles(ar, p, c.materials.size());
    ar.section("walls");
    ar.vec3s("wall points", s.wall_points);
    ar.vec3s("wall velocities", s.wall_velocities);
    if (ar.reading()) s.contacts = ContactState(c.box.boundaryWalls().size() + c.walls.size(), p.size());
    s.contacts.describeWalls(ar);
    ar.section("neighbour list");
    for (auto* ref : {&s.ref_x, &s.ref_y, &s.ref_z}) ar.array("reference positions", *ref);
    ar.section("pairs");
    s.contacts.describePairs(ar);
    if (ar.version() >= 2) {
      ar.section("frame");
      describeFrame(ar, s, p.size());
    }
    ar.section("end");
  }

  static void describeFrame(Archive& ar, Simulation::DynamicState& s, std::size_t particles) {
    bool present = s.frame != nullptr;
    ar.flag("frame flag", present);
    if (!present) return;
    ar.pod("frame material", s.frame_material);
    frame::Frame f = ar.reading() ? frame::Frame{} : *s.frame;
    describeFrameParts(ar, f);
    s.contacts.describeFrame(ar, particles, f.struts.size() + f.nodes.size() + f.plates.size());
    if (ar.reading()) s.frame = std::make_shared<const frame::Frame>(std::move(f));
  }

  static Archive write(const Simulation& sim) {
    Archive ar = Archive::writer(kCheckpointVersion);
    SimulationConfig config = sim.config();
    ParticleStore particles = sim.particles();
    Simulation::DynamicState state = sim.dynamicState();
    describe(ar, config, particles, state);
    return ar;
  }

  static std::unique_ptr<Simulation> read(Archive& ar, ThreadPool& pool) {
    SimulationConfig config;
    ParticleStore particles;
    Simulation::DynamicState state;
    describe(ar, config, particles, state);
    if (!ar.atEnd()) ar.fail("unexpected bytes after the state");
    auto sim = std::make_unique<Simulation>(config, pool);
    sim->mutableParticles() = std::move(particles);
    sim->restoreDynamicState(std::move(state));
    return sim;
  }
};

std::string packContainer(const ContainerMagic& magic, std::uint32_t version, std::string_view payload) {
  std::string out(magic, sizeof(ContainerMagic));
  const std::uint64_t len = payload.size();
  out.append(reinterpret_cast<const char*>(&version), sizeof version);
  out.append(reinterpret_cast<const char*>(&len), sizeof len);
  out += payload;
  const std::uint64_t sum = fnv1a(payload.data(), payload.size());
  out.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  return out;
}

Container unpackContainer(std::string_view bytes, const ContainerMagic& magic, const std::string& source) {
  constexpr std::size_t kHeader = sizeof(ContainerMagic) + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (bytes.size() < kHeader + sizeof(std::uint64_t))
    throw CheckpointError(source + ": truncated (only " + std::to_string(bytes.size()) + " bytes)");
  if (std::memcmp(bytes.data(), magic, sizeof(ContainerMagic)) != 0)
    throw CheckpointError(source + ": not a poreflow checkpoint of this kind (bad magic)");
  Container c;
  std::uint64_t len;
  std::memcpy(&c.version, bytes.data() + sizeof(ContainerMagic), sizeof c.version);
  std::memcpy(&len, bytes.data() + sizeof(ContainerMagic) + sizeof c.version, sizeof len);
  const std::size_t held = bytes.size() - kHeader - sizeof(std::uint64_t);
  if (len != held)
    throw CheckpointError(source + ": truncated or padded (payload length " + std::to_string(len) + ", file holds " +
                          std::to_string(held) + ")");
  c.payload = bytes.substr(kHeader, held);
  std::uint64_t stored;
  std::memcpy(&stored, bytes.data() + kHeader + held, sizeof stored);
  if (fnv1a(c.payload.data(), held) != stored)
    throw CheckpointError(source + ": checksum mismatch, the file is corrupted");
  return c;
}

std::string checkpointBytes(const Simulation& sim) {
  return packContainer(kMagic, kCheckpointVersion, CheckpointCodec::write(sim).bytes());
}

CheckpointLayout checkpointLayout(const Simulation& sim, ThreadPool& pool) {
  CheckpointLayout layout;
  const Archive written = CheckpointCodec::write(sim);
  layout.payload = written.bytes();
  layout.written = written.sections();
  Archive reader = Archive::reader(layout.payload, kCheckpointVersion, "checkpoint layout");
  CheckpointCodec::read(reader, pool);
  layout.read = reader.sections();
  return layout;
}

void saveCheckpoint(const Simulation& sim, const std::string& path) { writeFileAtomically(path, checkpointBytes(sim)); }

void writeFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw IoError("cannot create " + tmp + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t k = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (k < 0) {
      const std::string err = std::strerror(errno);
      ::close(fd);
      throw IoError("cannot write " + tmp + ": " + err);
    }
    done += static_cast<std::size_t>(k);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) throw IoError("cannot flush " + tmp + ": " + std::strerror(errno));
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw IoError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
}

std::string readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path);
  std::ostringstream s;
  s << in.rdbuf();  // a short read is the container's checksum's to find
  return s.str();
}

std::unique_ptr<Simulation> restoreFromBytes(const std::string& bytes, ThreadPool& pool, const std::string& source) {
  const Container c = unpackContainer(bytes, kMagic, source);
  const std::uint32_t version = c.version;
  if (version < 1 || version > kCheckpointVersion)
    throw CheckpointError(source + ": unsupported checkpoint version " + std::to_string(version) +
                          " (this build reads versions 1 to " + std::to_string(kCheckpointVersion) + ")");
  Archive ar = Archive::reader(c.payload, version, source);
  return CheckpointCodec::read(ar, pool);
}

std::unique_ptr<Simulation> loadCheckpoint(const std::string& path, ThreadPool& pool) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("cannot open checkpoint " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return restoreFromBytes(ss.str(), pool, path);
}

}  // namespace poreflow::engine
