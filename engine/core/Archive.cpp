#include "engine/core/Archive.hpp"

#include "engine/core/Error.hpp"

namespace poreflow::engine {

Archive Archive::writer(std::uint32_t version) {
  Archive a;
  a.m_version = version;
  return a;
}

Archive Archive::reader(std::string_view bytes, std::uint32_t version, std::string source) {
  Archive a;
  a.m_reading = true;
  a.m_version = version;
  a.m_in = bytes;
  a.m_source = std::move(source);
  return a;
}

void Archive::raw(const char* what, void* p, std::size_t n) {
  if (!m_reading) {
    m_out.append(static_cast<const char*>(p), n);
  } else {
    if (n > m_in.size() - m_pos) fail(std::string("truncated in ") + what);
    std::memcpy(p, m_in.data() + m_pos, n);
  }
  m_pos += n;
}

std::size_t Archive::checkedCount(const char* what, std::uint64_t n, std::size_t min_bytes) const {
  if (min_bytes > 0 && n > (m_in.size() - m_pos) / min_bytes) fail(std::string("truncated in ") + what);
  return static_cast<std::size_t>(n);
}

void Archive::vec3(const char* what, Vec3& v) {
  double c[3] = {v.x(), v.y(), v.z()};
  raw(what, c, sizeof c);
  v = Vec3(c[0], c[1], c[2]);
}

void Archive::str(const char* what, std::string& s) {
  std::uint64_t n = s.size();
  pod(what, n);
  if (m_reading) s.resize(checkedCount(what, n, 1));
  if (n) raw(what, s.data(), n);
}

void Archive::flag(const char* what, bool& b) { choice(what, b, 1); }

void Archive::vec3s(const char* what, std::vector<Vec3>& a) {
  sequence(what, a, 3 * sizeof(double), [&](Vec3& v) { vec3(what, v); });
}

void Archive::fail(const std::string& message) const { throw CheckpointError(m_source + ": " + message); }

}  // namespace poreflow::engine
