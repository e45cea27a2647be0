#pragma once
/// @file ProgressLine.hpp
/// The one-line progress of a job on the terminal (`poreflow run`, `poreflow bench --case
/// point`): its phase, simulated time, exits, clogs, speed and ETA.
#include <string>

#include "engine/experiment/Experiment.hpp"

namespace poreflow::cli {

/// Wall seconds as 1h02m or 3m07s; "?" when unknown (< 0).
std::string clock(double s);

std::string progressLine(const engine::experiment::JobProgress& p);

/// Prints progressLine(p) to stderr: rewritten in place on a terminal (`tty`), a line each else.
void printProgress(const engine::experiment::JobProgress& p, bool tty);

}  // namespace poreflow::cli
