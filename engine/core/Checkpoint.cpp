#include "engine/core/Checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>

#include "engine/core/Error.hpp"
#include "engine/core/Fnv1a.hpp"

namespace poreflow::engine {

namespace {

constexpr char kMagic[8] = {'P', 'F', 'C', 'K', 'P', 'T', '\0', '\n'};

std::uint64_t fnv1a(const char* data, std::size_t n) { return fnv1a64(std::string_view(data, n)); }
bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
bool positive(double x) { return std::isfinite(x) && x > 0.0; }

class Writer {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    m_out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void vec3(const Vec3& v) {
    pod(v.x());
    pod(v.y());
    pod(v.z());
  }
  void str(const std::string& s) {
    pod(static_cast<std::uint64_t>(s.size()));
    m_out += s;
  }
  template <class T>
  void array(const std::vector<T>& a) {
    pod(static_cast<std::uint64_t>(a.size()));
    if (!a.empty()) m_out.append(reinterpret_cast<const char*>(a.data()), a.size() * sizeof(T));
  }
  void vec3s(const std::vector<Vec3>& a) {
    pod(static_cast<std::uint64_t>(a.size()));
    for (const auto& v : a) vec3(v);
  }
  std::string& bytes() { return m_out; }

 private:
  std::string m_out;
};

class Reader {
 public:
  Reader(const char* data, std::size_t n, std::string source) : m_data(data), m_n(n), m_source(std::move(source)) {}
  template <class T>
  T pod(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, m_data + m_pos, sizeof(T));
    m_pos += sizeof(T);
    return v;
  }
  Vec3 vec3(const char* what) {
    const double x = pod<double>(what), y = pod<double>(what), z = pod<double>(what);
    return {x, y, z};
  }
  std::string str(const char* what) {
    const auto n = pod<std::uint64_t>(what);
    need(n, what);
    std::string s(m_data + m_pos, n);
    m_pos += n;
    return s;
  }
  template <class T>
  std::vector<T> array(const char* what) {
    const auto n = pod<std::uint64_t>(what);
    if (n > (m_n - m_pos) / sizeof(T)) fail(std::string("truncated in ") + what);
    std::vector<T> a(n);
    if (n) std::memcpy(a.data(), m_data + m_pos, n * sizeof(T));
    m_pos += n * sizeof(T);
    return a;
  }
  std::vector<Vec3> vec3s(const char* what) {
    const auto n = pod<std::uint64_t>(what);
    if (n > (m_n - m_pos) / 24) fail(std::string("truncated in ") + what);
    std::vector<Vec3> a;
    a.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) a.push_back(vec3(what));
    return a;
  }
  bool atEnd() const { return m_pos == m_n; }
  [[noreturn]] void fail(const std::string& msg) const { throw CheckpointError(m_source + ": " + msg); }

 private:
  void need(std::size_t k, const char* what) {
    if (k > m_n - m_pos) fail(std::string("truncated in ") + what);
  }
  const char* m_data;
  std::size_t m_n;
  std::size_t m_pos = 0;
  std::string m_source;
};

void writeConfig(Writer& w, const SimulationConfig& c) {
  w.pod(static_cast<std::uint64_t>(c.materials.size()));
  for (const auto& m : c.materials) {
    w.str(m.name);
    for (double v :
         {m.youngs_modulus_Pa, m.poisson_ratio, m.density_kg_m3, m.restitution, m.sliding_friction, m.rolling_friction})
      w.pod(v);
  }
  w.vec3(c.box.lo_m);
  w.vec3(c.box.hi_m);
  for (auto b : c.box.boundary) w.pod(static_cast<std::uint8_t>(b));
  w.pod(c.box.wall_material);
  w.pod(static_cast<std::uint64_t>(c.walls.size()));
  for (const auto& wall : c.walls) {
    w.str(wall.name);
    w.vec3(wall.point_m);
    w.vec3(wall.normal);
    w.vec3(wall.velocity_m_per_s);
    w.pod(wall.material);
  }
  w.vec3(c.gravity_m_per_s2);
  w.pod(c.dt_s);
  w.pod(static_cast<std::uint8_t>(c.model.tensile_normal_force));
  w.pod(static_cast<std::uint8_t>(c.model.tangential_dashpot));
  // Version 3: the switches for LIGGGHTS's choices.
  w.pod(static_cast<std::uint8_t>(c.model.coulomb_cap));
  w.pod(static_cast<std::uint8_t>(c.model.rolling_normal_force));
  w.pod(static_cast<std::uint8_t>(c.model.rolling_guard));
  w.pod(static_cast<std::uint8_t>(c.model.rolling_resists_twist));
  w.pod(static_cast<std::uint8_t>(c.model.frame_contact_radius));
  w.pod(static_cast<std::uint8_t>(c.model.frame_nodes));
  w.pod(c.skin_m);
  w.pod(c.max_overlap_fraction);
  w.pod(c.seed);
}

SimulationConfig readConfig(Reader& r, std::uint32_t version) {
  SimulationConfig c;
  const auto nm = r.pod<std::uint64_t>("materials");
  if (nm > 65535) r.fail("implausible material count");
  for (std::uint64_t k = 0; k < nm; ++k) {
    Material m;
    m.name = r.str("material name");
    m.youngs_modulus_Pa = r.pod<double>("material");
    m.poisson_ratio = r.pod<double>("material");
    m.density_kg_m3 = r.pod<double>("material");
    m.restitution = r.pod<double>("material");
    m.sliding_friction = r.pod<double>("material");
    m.rolling_friction = r.pod<double>("material");
    c.materials.push_back(m);
  }
  c.box.lo_m = r.vec3("box");
  c.box.hi_m = r.vec3("box");
  for (auto& b : c.box.boundary) {
    const auto v = r.pod<std::uint8_t>("box boundary");
    if (v > 2) r.fail("bad boundary kind");
    b = static_cast<Boundary>(v);
  }
  c.box.wall_material = r.pod<MaterialIndex>("box");
  const auto nw = r.pod<std::uint64_t>("walls");
  if (nw > 100000) r.fail("implausible wall count");
  for (std::uint64_t k = 0; k < nw; ++k) {
    Wall wall;
    wall.name = r.str("wall name");
    wall.point_m = r.vec3("wall");
    wall.normal = r.vec3("wall");
    wall.velocity_m_per_s = r.vec3("wall");
    wall.material = r.pod<MaterialIndex>("wall");
    c.walls.push_back(wall);
  }
  c.gravity_m_per_s2 = r.vec3("gravity");
  c.dt_s = r.pod<double>("dt");
  c.model.tensile_normal_force = r.pod<std::uint8_t>("model") != 0;
  c.model.tangential_dashpot = r.pod<std::uint8_t>("model") != 0;
  if (version >= 3) {
    using Sw = contact::ModelSwitches;
    auto choice = [&r](std::uint8_t last) {
      const auto v = r.pod<std::uint8_t>("model");
      if (v > last) r.fail("bad model switch");
      return v;
    };
    c.model.coulomb_cap = static_cast<Sw::CoulombCap>(choice(1));
    c.model.rolling_normal_force = static_cast<Sw::RollingNormalForce>(choice(1));
    c.model.rolling_guard = choice(1) != 0;
    c.model.rolling_resists_twist = choice(1) != 0;
    c.model.frame_contact_radius = static_cast<Sw::FrameContactRadius>(choice(1));
    c.model.frame_nodes = choice(1) != 0;
  }
  c.skin_m = r.pod<double>("skin");
  c.max_overlap_fraction = r.pod<double>("max_overlap_fraction");
  c.seed = r.pod<std::uint64_t>("seed");
  return c;
}

}  // namespace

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
  Writer w;
  SimulationConfig config = sim.config();
  writeConfig(w, config);
  const auto rng_state = sim.rng().state();
  for (auto v : rng_state) w.pod(v);
  const auto raw = sim.rawState();
  w.pod(raw.time_s);
  w.pod(raw.step);
  w.pod(raw.rebuilds);
  w.pod(raw.next_id);
  w.pod(raw.skin_m);
  w.pod(static_cast<std::uint8_t>(raw.forces_valid));
  const ParticleStore& p = sim.particles();
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty,
                        &p.tz, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    w.array(*a);
  w.array(p.id);
  w.array(p.material);
  w.vec3s(raw.wall_points);
  w.vec3s(raw.wall_velocities);
  w.vec3s(raw.wall_history);
  w.array(raw.ref_x);
  w.array(raw.ref_y);
  w.array(raw.ref_z);
  w.pod(static_cast<std::uint64_t>(raw.pair_history.size()));
  for (const auto& h : raw.pair_history) {
    w.pod(h.key);
    w.vec3(h.delta_t_m);
  }
  // Version 2: the frame, its parts and every particle's contacts with it.
  w.pod(static_cast<std::uint8_t>(raw.frame != nullptr));
  if (raw.frame) {
    const frame::Frame& f = *raw.frame;
    w.pod(raw.frame_material);
    w.vec3(f.lo_m);
    w.vec3(f.hi_m);
    w.pod(static_cast<std::uint8_t>(f.periodic_y));
    w.pod(static_cast<std::uint64_t>(f.strutCount()));
    w.pod(static_cast<std::uint64_t>(f.nodeCount()));
    w.pod(static_cast<std::uint64_t>(f.struts.size()));
    for (const auto& st : f.struts) {
      w.vec3(st.a_m);
      w.vec3(st.b_m);
      w.pod(st.end_radius_m);
      w.pod(st.mid_radius_m);
    }
    w.pod(static_cast<std::uint64_t>(f.nodes.size()));
    for (const auto& nd : f.nodes) {
      w.vec3(nd.centre_m);
      w.pod(nd.radius_m);
    }
    w.pod(static_cast<std::uint64_t>(f.plates.size()));
    for (const auto& pl : f.plates) {
      w.vec3(pl.centre_m);
      w.pod(pl.hole_diameter_m);
      w.pod(pl.thickness_m);
    }
    for (const auto& slots : raw.frame_slots)
      for (const auto& slot : slots) {
        w.pod(slot.part);
        w.vec3(slot.normal);
        w.vec3(slot.history);
        w.pod(slot.rolling_capacity);
      }
  }

  return packContainer(kMagic, kCheckpointVersion, w.bytes());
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

std::unique_ptr<Simulation> restoreFromBytes(const std::string& bytes, ThreadPool& pool, const std::string& source) {
  const Container c = unpackContainer(bytes, kMagic, source);
  const std::uint32_t version = c.version;
  if (version < 1 || version > kCheckpointVersion)
    throw CheckpointError(source + ": unsupported checkpoint version " + std::to_string(version) +
                          " (this build reads versions 1 to " + std::to_string(kCheckpointVersion) + ")");
  const char* payload = c.payload.data();
  const std::size_t len = c.payload.size();
  Reader r(payload, len, source);
  SimulationConfig config = readConfig(r, version);
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(config, pool);
  } catch (const InputError& e) {
    r.fail(std::string("invalid configuration: ") + e.what());
  }
  std::array<std::uint64_t, 4> rng_state;
  for (auto& v : rng_state) v = r.pod<std::uint64_t>("rng");
  sim->rng().setState(rng_state);
  Simulation::RawState raw;
  raw.time_s = r.pod<double>("time");
  raw.step = r.pod<std::uint64_t>("step");
  raw.rebuilds = r.pod<std::uint64_t>("rebuilds");
  raw.next_id = r.pod<ParticleId>("next_id");
  raw.skin_m = r.pod<double>("skin");
  raw.forces_valid = r.pod<std::uint8_t>("forces_valid") != 0;
  ParticleStore& p = sim->mutableParticles();
  for (auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz,
                  &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    *a = r.array<double>("particles");
  p.id = r.array<ParticleId>("particle ids");
  p.material = r.array<MaterialIndex>("particle materials");
  const std::size_t n = p.id.size();
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty,
                        &p.tz, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    if (a->size() != n) r.fail("particle arrays differ in length");
  if (p.material.size() != n) r.fail("particle arrays differ in length");
  for (auto m : p.material)
    if (m >= config.materials.size()) r.fail("particle material index out of range");
  raw.wall_points = r.vec3s("wall points");
  raw.wall_velocities = r.vec3s("wall velocities");
  raw.wall_history = r.vec3s("wall history");
  raw.ref_x = r.array<double>("reference positions");
  raw.ref_y = r.array<double>("reference positions");
  raw.ref_z = r.array<double>("reference positions");
  const auto nh = r.pod<std::uint64_t>("pair history");
  if (nh > len / 32) r.fail("truncated in pair history");
  raw.pair_history.reserve(nh);
  for (std::uint64_t k = 0; k < nh; ++k) {
    const auto key = r.pod<std::uint64_t>("pair history");
    raw.pair_history.push_back({key, r.vec3("pair history")});
  }
  if (version >= 2 && r.pod<std::uint8_t>("frame flag") != 0) {
    auto f = std::make_shared<frame::Frame>();
    raw.frame_material = r.pod<MaterialIndex>("frame material");
    f->lo_m = r.vec3("frame box");
    f->hi_m = r.vec3("frame box");
    f->periodic_y = r.pod<std::uint8_t>("frame") != 0;
    f->frame_struts = r.pod<std::uint64_t>("frame");
    f->frame_nodes = r.pod<std::uint64_t>("frame");
    auto count = [&](const char* what, std::size_t bytes_each) {
      const auto k = r.pod<std::uint64_t>(what);
      if (k > len / bytes_each) r.fail(std::string("truncated in ") + what);
      return k;
    };
    const auto ns = count("frame struts", 64);
    for (std::uint64_t k = 0; k < ns; ++k) {
      frame::Strut st;
      st.a_m = r.vec3("frame strut");
      st.b_m = r.vec3("frame strut");
      st.end_radius_m = r.pod<double>("frame strut");
      st.mid_radius_m = r.pod<double>("frame strut");
      if (!finite(st.a_m) || !finite(st.b_m) || !positive(st.end_radius_m) || !positive(st.mid_radius_m))
        r.fail("frame strut " + std::to_string(k) + " has a non-finite end or a radius that is not positive");
      f->struts.push_back(st);
    }
    const auto nn = count("frame nodes", 32);
    for (std::uint64_t k = 0; k < nn; ++k) {
      frame::FrameNode nd;
      nd.centre_m = r.vec3("frame node");
      nd.radius_m = r.pod<double>("frame node");
      if (!finite(nd.centre_m) || !positive(nd.radius_m))
        r.fail("frame node " + std::to_string(k) + " has a non-finite centre or a radius that is not positive");
      f->nodes.push_back(nd);
    }
    const auto np = count("frame plates", 40);
    for (std::uint64_t k = 0; k < np; ++k) {
      frame::OrificePlate pl;
      pl.centre_m = r.vec3("frame plate");
      pl.hole_diameter_m = r.pod<double>("frame plate");
      pl.thickness_m = r.pod<double>("frame plate");
      if (!finite(pl.centre_m) || !positive(pl.hole_diameter_m) || !positive(pl.thickness_m))
        r.fail("frame plate " + std::to_string(k) + " has a non-finite centre or a size that is not positive");
      f->plates.push_back(pl);
    }
    const std::size_t parts = f->struts.size() + f->nodes.size() + f->plates.size();
    raw.frame_slots.resize(n);
    for (auto& slots : raw.frame_slots)
      for (auto& slot : slots) {
        slot.part = r.pod<std::uint32_t>("frame contacts");
        if (slot.part != Simulation::kNoFramePart && slot.part >= parts) r.fail("frame contact names no part");
        slot.normal = r.vec3("frame contacts");
        slot.history = r.vec3("frame contacts");
        slot.rolling_capacity = r.pod<double>("frame contacts");
      }
    raw.frame = std::move(f);
  }
  if (!r.atEnd()) r.fail("unexpected bytes after the state");
  sim->restoreRawState(raw);
  return sim;
}

std::unique_ptr<Simulation> loadCheckpoint(const std::string& path, ThreadPool& pool) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("cannot open checkpoint " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return restoreFromBytes(ss.str(), pool, path);
}

}  // namespace poreflow::engine
