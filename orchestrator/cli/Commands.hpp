#pragma once
/// @file Commands.hpp
/// Subcommands of the `poreflow` CLI. Each takes the arguments after its name and returns the
/// process exit status (0 ok, 1 failure of the run, 2 bad usage or input).
#include <string>
#include <vector>

namespace poreflow::cli {

using Args = std::vector<std::string>;

int simCommand(const Args& args);
int benchCommand(const Args& args);
int frameCommand(const Args& args);
int runCommand(const Args& args);
int clogstatsCommand(const Args& args);

}  // namespace poreflow::cli
