#include "orchestrator/cli/Options.hpp"

#include <cmath>
#include <stdexcept>

#include "engine/core/Error.hpp"

namespace poreflow::cli {

bool wantsHelp(const std::vector<std::string>& args) {
  for (const auto& a : args)
    if (a == "--help" || a == "-h") return true;
  return false;
}

const std::string& optionValue(const std::vector<std::string>& args, std::size_t& k) {
  if (k + 1 >= args.size()) throw engine::InputError("option " + args[k] + " needs a value");
  return args[++k];
}

long long integerOption(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw engine::InputError(option + " expects an integer, got '" + text + "'");
  return v;
}

double numberOption(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw engine::InputError(option + " expects a finite number, got '" + text + "'");
  return v;
}

}  // namespace poreflow::cli
