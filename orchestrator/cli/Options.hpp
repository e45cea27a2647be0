#pragma once
/// @file Options.hpp
/// Parsing of CLI option values, with errors that name the option (engine::InputError).
#include <string>
#include <vector>

namespace poreflow::cli {

/// Whether the arguments ask for the command's help (--help or -h anywhere).
bool wantsHelp(const std::vector<std::string>& args);
/// The value after the option args[k] (k then points at it); InputError if there is none.
const std::string& optionValue(const std::vector<std::string>& args, std::size_t& k);
/// A whole decimal integer, e.g. "--steps 100".
long long integerOption(const std::string& option, const std::string& text);
/// A finite decimal number, e.g. "--lx-mm 6.5".
double numberOption(const std::string& option, const std::string& text);

}  // namespace poreflow::cli
