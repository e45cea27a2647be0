#include "orchestrator/jobdir/FillCache.hpp"

#include <unistd.h>

#include <atomic>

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
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  if (!fs::is_regular_file(file, ec)) throw engine::IoError(file.string() + " is not a file");
  return engine::readFileBytes(file.string());
}

void FillCache::keep(const std::string& fill_hash, const std::string& bytes) const {
  const fs::path file = fileOf(fill_hash);
  std::error_code ec;
  fs::create_directories(m_dir, ec);
  if (ec) throw engine::IoError("cannot make " + m_dir.string() + ": " + ec.message());
  // A temporary of this host, process and call alone: writers of one fill (threads, processes,
  // nodes on a shared folder) each rename a whole file.
  static std::atomic<unsigned long> calls{0};
  char host[256] = "host";
  ::gethostname(host, sizeof host - 1);
  const fs::path tmp =
      m_dir / (fill_hash + "." + host + "." + std::to_string(::getpid()) + "." + std::to_string(++calls) + ".part");
  try {
    engine::writeFileAtomically(tmp.string(), bytes);
  } catch (...) {
    fs::remove(tmp, ec);
    fs::remove(tmp.string() + ".tmp", ec);
    throw;
  }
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
