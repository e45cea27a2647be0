#pragma once
/// @file Archive.hpp
/// One description of a binary layout, for reading and for writing. A checkpoint section is a
/// function of an Archive that names each field once. The writer appends the fields and the
/// reader fills them, so the two cannot drift apart. Little-endian, as x86-64 and ARM64 write it.
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "engine/core/Types.hpp"

namespace poreflow::engine {

class Archive {
 public:
  /// A writer of layout `version` (the newest a build knows).
  static Archive writer(std::uint32_t version);
  /// A reader of `bytes` in layout `version`; errors name `source`.
  static Archive reader(std::string_view bytes, std::uint32_t version, std::string source);

  bool reading() const { return m_reading; }
  std::uint32_t version() const { return m_version; }

  /// A trivially copyable value, as its bytes.
  template <class T>
  void pod(const char* what, T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    raw(what, &v, sizeof(T));
  }
  void vec3(const char* what, Vec3& v);
  /// A u64 length, then the characters.
  void str(const char* what, std::string& s);
  /// One byte, 0 or 1.
  void flag(const char* what, bool& b);
  /// An enum as one byte; the reader refuses a value beyond `last`.
  template <class E>
  void choice(const char* what, E& v, unsigned last) {
    auto byte = static_cast<std::uint8_t>(v);
    pod(what, byte);
    if (byte > last) fail(std::string("bad value ") + std::to_string(byte) + " in " + what);
    v = static_cast<E>(byte);
  }
  /// A u64 count, then the elements' bytes.
  template <class T>
  void array(const char* what, std::vector<T>& a) {
    static_assert(std::is_trivially_copyable_v<T>);
    std::uint64_t n = a.size();
    pod(what, n);
    if (m_reading) a.resize(checkedCount(what, n, sizeof(T)));
    if (n) raw(what, a.data(), n * sizeof(T));
  }
  /// A u64 count, then each element described by each(element); the reader refuses a count the
  /// bytes left could not hold at min_bytes per element.
  template <class T, class Each>
  void sequence(const char* what, std::vector<T>& a, std::size_t min_bytes, Each&& each) {
    std::uint64_t n = a.size();
    pod(what, n);
    if (m_reading) a.resize(checkedCount(what, n, min_bytes));
    for (auto& e : a) each(e);
  }
  /// A u64 count, then x, y, z of each.
  void vec3s(const char* what, std::vector<Vec3>& a);

  /// The reader refuses the bytes with `message` unless ok (the writer writes a valid state). A
  /// literal, so that a check run per particle or contact builds no string.
  void require(bool ok, const char* message) const {
    if (!ok && m_reading) fail(message);
  }
  [[noreturn]] void fail(const std::string& message) const;

  /// Marks where a named section starts, for the layout a test compares between the sides.
  void section(const char* name) { m_sections.push_back({name, m_pos}); }
  struct Section {
    std::string name;
    std::size_t offset;
  };
  const std::vector<Section>& sections() const { return m_sections; }

  bool atEnd() const { return m_pos == m_in.size(); }
  /// The writer's bytes.
  const std::string& bytes() const { return m_out; }

 private:
  Archive() = default;
  /// Copies n bytes from p onto the end (writer) or into p from the input (reader).
  void raw(const char* what, void* p, std::size_t n);
  std::size_t checkedCount(const char* what, std::uint64_t n, std::size_t min_bytes) const;

  bool m_reading = false;
  std::uint32_t m_version = 0;
  std::string m_out;
  std::string_view m_in;
  std::size_t m_pos = 0;  ///< bytes read, or written
  std::string m_source;
  std::vector<Section> m_sections;
};

}  // namespace poreflow::engine
