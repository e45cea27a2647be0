#include "orchestrator/jobdir/JobDirectory.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"
#include "engine/io/JsonInput.hpp"

namespace poreflow::jobdir {

using engine::InputError;
using engine::IoError;
using json = nlohmann::json;

JobDirectory::JobDirectory(const fs::path& dir, bool create) : m_dir(dir) {
  std::error_code ec;
  if (!create && !fs::is_directory(m_dir, ec)) throw InputError("no job directory " + m_dir.string());
  if (create) fs::create_directories(m_dir, ec);
  if (ec || !fs::is_directory(m_dir))
    throw IoError("cannot make the job directory " + m_dir.string() + (ec ? ": " + ec.message() : ""));
  const fs::path lock = m_dir / ".lock";
  m_lock_fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (m_lock_fd < 0) throw IoError("cannot open " + lock.string() + ": " + std::strerror(errno));
  // flock: released by the kernel when the process dies, SIGKILL included.
  if (::flock(m_lock_fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(m_lock_fd);
    m_lock_fd = -1;
    if (err == EWOULDBLOCK) throw JobDirectoryBusy("the job directory " + m_dir.string() + " is in use by another run");
    throw IoError("cannot lock " + lock.string() + ": " + std::strerror(err));
  }
}

JobDirectory::~JobDirectory() {
  if (m_lock_fd >= 0) ::close(m_lock_fd);
}

std::optional<json> JobDirectory::storedSpec() const {
  if (!fs::exists(jobFile())) return std::nullopt;
  return engine::readJsonFile(jobFile().string());
}

void JobDirectory::checkHolds(const engine::experiment::JobSpec& spec, bool resume) const {
  const std::optional<json> stored = storedSpec();
  if (!stored) {
    if (resume) throw InputError("--resume: " + m_dir.string() + " holds no job (no job.json)");
    return;
  }
  // Compared canonically: a job.json written by hand (defaults left out) is the same job.
  json canonical;
  try {
    canonical = engine::experiment::parseJobSpec(*stored).canonical;
  } catch (const InputError& e) {
    throw InputError(jobFile().string() + " is not a job this version runs: " + e.what());
  }
  const std::vector<std::string> diff = engine::experiment::specDifferences(canonical, spec.canonical);
  if (diff.empty()) return;
  std::string fields;
  for (const auto& d : diff) fields += (fields.empty() ? "" : ", ") + d;
  bool window_only = true;
  for (const auto& d : diff) window_only = window_only && d.rfind("window.", 0) == 0;
  if (window_only && resume) return;  // an extension: the runner checks the rest
  throw InputError(m_dir.string() + " holds another job's files (it differs in " + fields + ")" +
                   (window_only ? "; --resume extends that run to this window" : "; use another --out"));
}

std::optional<std::string> JobDirectory::readCheckpoint() const {
  if (!hasCheckpoint()) return std::nullopt;
  return engine::readFileBytes(checkpointFile().string());
}

void JobDirectory::writeJob(const engine::experiment::JobSpec& spec) const {
  engine::writeFileAtomically(jobFile().string(), spec.canonical.dump(2) + "\n");
}

void JobDirectory::writeResult(const json& result, const json& series) const {
  engine::writeFileAtomically(seriesFile().string(), series.dump() + "\n");
  engine::writeFileAtomically(resultFile().string(), result.dump(2) + "\n");
}

void JobDirectory::writeCheckpoint(const std::string& bytes) const {
  engine::writeFileAtomically(checkpointFile().string(), bytes);
}

void JobDirectory::appendLog(const std::string& line) const {
  std::ofstream out(logFile(), std::ios::app);
  out << line << '\n';
  if (!out) throw IoError("cannot append to " + logFile().string());
}

}  // namespace poreflow::jobdir
