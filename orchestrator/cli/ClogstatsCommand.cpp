// `poreflow clogstats`: the clog statistics (engine/stats/ClogStatistics.hpp) of a list of
// exit times read from a JSON file, printed as one JSON object (--json) or a short summary.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "engine/core/Error.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/io/JsonInput.hpp"
#include "engine/stats/ClogStatistics.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;

namespace {

double numberKey(const nlohmann::json& j, const std::string& file, const char* key) {
  if (!j.is_number()) throw InputError(file + ": \"" + key + "\" must be a number (seconds)");
  return j.get<double>();
}

// The input file: {"exit_times": [...], "t_c", "t_start_s", "t_end_s", "arrested"}; every other
// key is refused, so a misspelt option is not silently ignored.
std::vector<double> readInput(const std::string& path, ClogStatsOptions& o) {
  const std::string file = path == "-" ? "stdin" : path;
  std::ostringstream in;  // the whole of stdin at once: a character iterator costs more than the fit
  if (path == "-") in << std::cin.rdbuf();
  const nlohmann::json j = path == "-" ? parseJsonStrict(in.str(), file) : readJsonFile(path);
  if (!j.is_object()) throw InputError(file + ": expected a JSON object {\"exit_times\": [...]}");
  std::vector<double> t;
  bool have_times = false;
  // A run's series.json (poreflow run): its exit times and window; its other series ignored.
  const bool series = j.contains("exit_times_s") && j.contains("spec_hash");
  for (const auto& [key, value] : j.items()) {
    if (series && key != "exit_times_s" && key != "t_start_s" && key != "t_end_s" && key != "arrested" && key != "t_c")
      continue;
    if (key == "exit_times" || (series && key == "exit_times_s")) {
      if (!value.is_array()) throw InputError(file + ": \"" + key + "\" must be an array of seconds");
      for (std::size_t i = 0; i < value.size(); ++i) {
        if (!value[i].is_number()) throw InputError(file + ": " + key + "[" + std::to_string(i) + "] is not a number");
        t.push_back(value[i].get<double>());
      }
      have_times = true;
    } else if (key == "t_c") {
      o.t_c_s = numberKey(value, file, "t_c");
    } else if (key == "t_start_s") {
      o.t_start_s = numberKey(value, file, "t_start_s");
    } else if (key == "t_end_s") {
      o.t_end_s = numberKey(value, file, "t_end_s");
    } else if (key == "arrested") {
      if (!value.is_boolean()) throw InputError(file + ": \"arrested\" must be true or false");
      o.arrested = value.get<bool>();
    } else {
      throw InputError(file + ": unknown key '" + key + "' (known: exit_times, t_c, t_start_s, t_end_s, arrested)");
    }
  }
  if (!have_times) throw InputError(file + ": missing \"exit_times\" (or a run's series.json)");
  return t;
}

int intIn(const std::string& option, const std::string& text, long long lo, long long hi) {
  const long long v = integerOption(option, text);
  if (v < lo || v > hi)
    throw InputError(option + " must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " + text +
                     ")");
  return static_cast<int>(v);
}

std::string orNone(const std::optional<double>& v, const char* fmt = "%.4g") {
  if (!v) return "none";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, *v);
  return buf;
}

void printSummary(const ClogStats& r) {
  std::printf("exits               %zu in [%g, %g] s (lead-in %g s)\n", r.n_exits, r.t_start_s, r.t_end_s, r.lead_in_s);
  std::printf("t_c                 %s s (%s)\n", orNone(r.t_c_s).c_str(), r.t_c_automatic ? "automatic" : "given");
  std::printf("clogs               %zu complete, <tau> %s s; open at the end: %s s%s\n", r.nClogs(),
              orNone(r.mean_clog_s).c_str(), orNone(r.censored_clog_s).c_str(), r.arrested ? " (arrested)" : "");
  std::printf("avalanches          %zu complete, <s> %s; cut by the window: first %zu, last %zu\n",
              r.avalanche_sizes.size(), orNone(r.mean_avalanche_size).c_str(), r.first_avalanche_size,
              r.last_avalanche_size);
  if (r.fit) {
    std::printf("alpha               %.3f", r.fit->alpha);
    if (r.alpha_ci) std::printf(", 95%% CI [%.3f, %.3f]", (*r.alpha_ci)[0], (*r.alpha_ci)[1]);
    std::printf("; x_min %.4g s, n_tail %d%s\n", r.fit->x_min_s, r.fit->n_tail,
                r.fit->censored_in_tail ? " + 1 censored" : "");
    std::printf("fit                 KS %.4f, gof p %s, P(alpha > 1) %s\n", r.fit->ks_distance,
                orNone(r.gof_p_value, "%.2f").c_str(), orNone(r.p_alpha_gt_1, "%.3f").c_str());
  } else {
    std::printf("alpha               none (too few clogs for a tail fit)\n");
  }
  std::printf("alpha at t_c/2, 2t_c %s, %s\n", orNone(r.alpha_at_half_t_c, "%.3f").c_str(),
              orNone(r.alpha_at_double_t_c, "%.3f").c_str());
  std::printf("state               %s (%s)\n", toString(r.state).c_str(), r.state_certain ? "certain" : "not certain");
}

constexpr const char* kUsage =
    "usage: poreflow clogstats FILE|- [--t-c-s X] [--bootstrap N] [--gof-sets N] [--min-tail K]\n"
    "                          [--threads N] [--seed S] [--json]\n"
    "The clog statistics of a list of exit times (the paper's Sec. 3): clogs (gaps > t_c),\n"
    "avalanches, the power-law tail of the clog lifetimes P(T > tau) ~ tau^-alpha with its\n"
    "bootstrap CI and goodness of fit, and the flow state. FILE (- for stdin) is a run's\n"
    "series.json or {\"exit_times\": [s...], \"t_c\", \"t_start_s\", \"t_end_s\", \"arrested\"}.\n"
    "  --t-c-s X      the clog threshold t_c [s] (default: chosen from the gaps)\n"
    "  --bootstrap N  bootstrap resamples for the CI of alpha (default 1000)\n"
    "  --gof-sets N   synthetic sets for the goodness-of-fit p-value (default 200)\n"
    "  --min-tail K   fewest clogs in the tail for a fit (default 10)\n"
    "  --threads N    threads for the refits (default: the CPUs it may use; same results on any N)\n"
    "  --seed S       the resampling's seed; --json prints one JSON object\n"
    "Exit status: 0 done; 2 bad usage or input.\n";

}  // namespace

int clogstatsCommand(const Args& args) {
  if (wantsHelp(args)) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  ClogStatsOptions o;
  o.threads = usableCpus();
  std::optional<double> t_c_option;
  std::string file;
  bool json = false;
  ClogStats r;
  try {
    for (std::size_t k = 0; k < args.size(); ++k) {
      const std::string& a = args[k];
      auto value = [&]() -> const std::string& { return optionValue(args, k); };
      if (a == "--t-c-s") t_c_option = numberOption(a, value());
      else if (a == "--bootstrap") o.bootstrap = intIn(a, value(), 0, 1000000);
      else if (a == "--gof-sets") o.gof_sets = intIn(a, value(), 0, 1000000);
      else if (a == "--min-tail") o.min_tail = intIn(a, value(), 2, 1000000000);
      else if (a == "--threads") o.threads = std::min(intIn(a, value(), 1, 1024), usableCpus());  // more only wait
      else if (a == "--seed") {
        const long long s = integerOption(a, value());
        if (s < 0) throw InputError("--seed must be >= 0");
        o.seed = static_cast<std::uint64_t>(s);
      } else if (a == "--json") json = true;
      else if (a.size() > 1 && a[0] == '-') throw InputError("unknown option '" + a + "'");
      else if (!file.empty()) throw InputError("one input FILE only (got '" + file + "' and '" + a + "')");
      else file = a;
    }
    if (file.empty()) throw InputError("missing input FILE (a JSON object with \"exit_times\"; - for stdin)");
    const std::vector<double> t = readInput(file, o);
    if (t_c_option) o.t_c_s = t_c_option;  // the command line overrides the file
    r = analyseExits(t, o);
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow clogstats: %s\n", e.what());
    return 2;
  }
  if (json) std::printf("%s\n", toJson(r).dump().c_str());
  else printSummary(r);
  return 0;
}

}  // namespace poreflow::cli
