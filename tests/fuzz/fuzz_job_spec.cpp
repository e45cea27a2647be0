// libFuzzer target: a job spec as `poreflow run` and the daemon read it (the strict JSON reader,
// the schema check, the plan). Bad input must end in InputError, never in a crash, a hang or
// another exception. Built by tests/fuzz/CMakeLists.txt: with clang and -fsanitize=fuzzer for
// fuzzing, and with the project's compiler as a replay of the committed corpus in the unit tier.
#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/core/Error.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/io/JsonInput.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace poreflow::engine;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto spec = experiment::parseJobSpec(parseJsonStrict(text, "fuzz"));
    experiment::planJob(spec);
    // The canonical form is a fixed point: parsed again, the same point.
    if (experiment::parseJobSpec(spec.canonical).hash != spec.hash) __builtin_trap();
  } catch (const InputError&) {
  }
  return 0;
}
