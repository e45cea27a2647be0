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
// Talking to a poreflowd (DaemonCommands.cpp).
int submitCommand(const Args& args);
int statusCommand(const Args& args);
int diagramCommand(const Args& args);
int froudeCommand(const Args& args);
int cancelCommand(const Args& args);
int retryCommand(const Args& args);

}  // namespace poreflow::cli
