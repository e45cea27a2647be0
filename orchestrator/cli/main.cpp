#include <cstdio>
#include <exception>
#include <string>

#include "engine/experiment/Experiment.hpp"
#include "orchestrator/cli/Commands.hpp"

namespace {
void usage() {
  std::fputs(
      "usage: poreflow <command> [options]\n"
      "commands:\n"
      "  sim SCENE.json --out FILE   run a JSON scene, write the trajectory (CSV or JSON lines)\n"
      "  sim --schema                print the scene's JSON Schema\n"
      "  bench --case bed|pour|orifice|frame [--threads T] [--steps S] [--json]\n"
      "        [--cache-dir DIR] [--write-liggghts-data FILE] [--write-liggghts-mesh FILE.stl]\n"
      "                              time the engine in particle-steps per second\n"
      "  frame [--lx-mm 6 --ly-mm 3 --lz-mm 20 --spacing-mm 1 --seed N --section-mm2 0.0104\n"
      "         --taper 0.6 --periodic-y --samples N --vtk FILE --stl FILE --json]\n"
      "                              build the Voronoi frame, print N_D, V_F, D, V_p\n"
      "  run JOB.json [--out DIR] [--resume] [--threads T] [--plan] ...\n"
      "                              run one job (schema/job.schema.json) in a job directory:\n"
      "                              fill, release, exits, clog statistics (poreflow run --help)\n"
      "  clogstats FILE|- [--t-c-s X] [--bootstrap N] [--gof-sets N] [--min-tail K] [--seed S]\n"
      "            [--json]          clogs, avalanches, alpha with CI and the flow state of the\n"
      "                              exit times in FILE {\"exit_times\": [s...], ...} or a run's\n"
      "                              series.json\n"
      "  submit SWEEP.json [--dry-run] submit a sweep to poreflowd (or price it)\n"
      "  status [SWEEP]              sweeps, or one sweep's jobs, with progress and ETA\n"
      "  diagram [--x A --y B ...]   the phase diagram;  froude [--mu_s V]  Fr_m and the Eq. 2 fit\n"
      "  cancel JOB | --sweep N;  retry JOB [--fresh]\n"
      "                              (these take --url URL, --token T, --json; COMMAND --help)\n"
      "  --version                   print poreflow's version\n"
      "Units: mm in job files and frame options, metres in scenes, VTK and STL output.\n"
      "Exit status: 0 ok; 1 the run failed; 2 bad usage or input; 75 (run) stopped, resumable.\n",
      stderr);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage();
    return 2;
  }
  const std::string cmd = argv[1];
  poreflow::cli::Args args(argv + 2, argv + argc);
  try {
    if (cmd == "sim") return poreflow::cli::simCommand(args);
    if (cmd == "bench") return poreflow::cli::benchCommand(args);
    if (cmd == "frame") return poreflow::cli::frameCommand(args);
    if (cmd == "run") return poreflow::cli::runCommand(args);
    if (cmd == "clogstats") return poreflow::cli::clogstatsCommand(args);
    if (cmd == "submit") return poreflow::cli::submitCommand(args);
    if (cmd == "status") return poreflow::cli::statusCommand(args);
    if (cmd == "diagram") return poreflow::cli::diagramCommand(args);
    if (cmd == "froude") return poreflow::cli::froudeCommand(args);
    if (cmd == "cancel") return poreflow::cli::cancelCommand(args);
    if (cmd == "retry") return poreflow::cli::retryCommand(args);
    if (cmd == "--version" || cmd == "version") {
      std::printf("poreflow %s\n", poreflow::engine::experiment::poreflowVersion());
      return 0;
    }
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
      usage();
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "poreflow %s: %s\n", cmd.c_str(), e.what());
    return 1;
  }
  std::fprintf(stderr, "poreflow: unknown command '%s'\n", cmd.c_str());
  usage();
  return 2;
}
