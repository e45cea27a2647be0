#include "orchestrator/jobdir/FillCache.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"

namespace poreflow::jobdir {

namespace fs = std::filesystem;

FillCache::FillCache(fs::path dir) : m_dir(std::move(dir)) {}

fs::path FillCache::fileOf(const std::string& fill_hash) const {
  bool hex = fill_hash.size() == 16;
  for (const char c : fill_hash) hex = hex && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
  if (!hex) throw engine::InputError("fill cache: \"" + fill_hash + "\" is no fill hash (16 lowercase hex digits)");
  return m_dir / (fill_hash + ".pffill");
}

std::optional<std::string> FillCache::find(const std::string& fill_hash) const {
  const fs::path file = fileOf(fill_hash);
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  if (!in && !in.eof()) throw engine::IoError("cannot read " + file.string());
  return s.str();
}

void FillCache::keep(const std::string& fill_hash, const std::string& bytes) const {
  const fs::path file = fileOf(fill_hash);
  std::error_code ec;
  fs::create_directories(m_dir, ec);
  if (ec) throw engine::IoError("cannot make " + m_dir.string() + ": " + ec.message());
  // A temporary of this process and call alone: two writers of one fill each rename a whole file.
  static std::atomic<unsigned long> calls{0};
  const fs::path tmp = m_dir / (fill_hash + "." + std::to_string(::getpid()) + "." + std::to_string(++calls) + ".part");
  engine::writeFileAtomically(tmp.string(), bytes);
  fs::rename(tmp, file, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw engine::IoError("cannot rename " + tmp.string() + " to " + file.string() + ": " + why);
  }
}

engine::experiment::FillStore FillCache::store() const {
  return {.find = [cache = *this](const std::string& h) { return cache.find(h); },
          .keep = [cache = *this](const std::string& h, const std::string& b) { cache.keep(h, b); }};
}

}  // namespace poreflow::jobdir
