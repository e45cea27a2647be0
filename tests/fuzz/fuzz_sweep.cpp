// libFuzzer target: a sweep as POST /api/v1/sweeps reads it (the strict JSON reader, then the
// sweep's checks and every grid point's job spec and plan). Bad input must end in a
// RequestError naming a field, never in a crash, a hang or another exception.
#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/core/Error.hpp"
#include "engine/io/JsonInput.hpp"
#include "orchestrator/api/SweepRequest.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto body = poreflow::engine::parseJsonStrict(text, "fuzz");
    const auto sweep = poreflow::api::parseSweepRequest(body);
    if (sweep.submission.jobs.empty() || sweep.submission.jobs.size() > poreflow::api::kMaxJobsPerSweep)
      __builtin_trap();
  } catch (const poreflow::engine::InputError&) {
  } catch (const poreflow::api::RequestError& e) {
    if (e.status() < 400 || e.status() > 499) __builtin_trap();
  }
  return 0;
}
