#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/io/SceneRunner.hpp"
#include "orchestrator/cli/Commands.hpp"
#include "orchestrator/cli/Options.hpp"

namespace poreflow::cli {

using namespace poreflow::engine;

namespace {
constexpr const char* kUsage =
    "usage: poreflow sim SCENE.json [--out FILE]   |   poreflow sim --schema\n"
    "Runs a JSON scene (schema/scene.schema.json; SI units: metres, seconds, kg) and writes its\n"
    "trajectory to FILE (default stdout) in the scene's output format (CSV or JSON lines), with\n"
    "the step, simulated time and an ETA on stderr. --schema prints the scene's JSON Schema.\n"
    "Exit status: 0 done; 1 the run blew up; 2 bad usage or a bad scene.\n";
}  // namespace

int simCommand(const Args& args) {
  if (wantsHelp(args)) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  std::string scene_path, out_path;
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (args[k] == "--schema") {
      std::cout << sceneSchemaText();
      return 0;
    } else if (args[k] == "--out" && k + 1 < args.size()) {
      out_path = args[++k];
    } else if (!args[k].empty() && args[k][0] == '-') {
      std::fprintf(stderr, "poreflow sim: unknown option '%s'\n", args[k].c_str());
      return 2;
    } else if (scene_path.empty()) {
      scene_path = args[k];
    } else {
      std::fprintf(stderr, "poreflow sim: unexpected argument '%s'\n", args[k].c_str());
      return 2;
    }
  }
  if (scene_path.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  std::ifstream in(scene_path);
  if (!in) {
    std::fprintf(stderr, "poreflow sim: cannot read %s\n", scene_path.c_str());
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  Scene scene;
  try {
    scene = parseSceneText(text.str());
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow sim: %s: %s\n", scene_path.c_str(), e.what());
    return 2;
  }
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!out_path.empty()) {
    file.open(out_path);
    if (!file) {
      std::fprintf(stderr, "poreflow sim: cannot write %s\n", out_path.c_str());
      return 2;
    }
    out = &file;
  }
  std::fprintf(stderr, "poreflow sim: dt = %.4g s, %llu steps, %d thread(s)\n", scene.config.dt_s,
               static_cast<unsigned long long>(scene.steps), scene.threads);
  try {
    runScene(scene, *out, [](const SceneProgress& p) {
      std::fprintf(stderr, "step %llu/%llu  t = %.6g s  wall %.1f s  ETA %.1f s\n",
                   static_cast<unsigned long long>(p.step), static_cast<unsigned long long>(p.steps), p.time_s,
                   p.wall_s, p.eta_s);
    });
  } catch (const InputError& e) {
    std::fprintf(stderr, "poreflow sim: %s\n", e.what());
    return 2;
  } catch (const BlowUpError& e) {
    std::fprintf(stderr, "poreflow sim: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace poreflow::cli
