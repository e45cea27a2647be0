#pragma once
/// @file Error.hpp
/// Exceptions thrown by the engine. Each message names the offending field or particle.
#include <stdexcept>
#include <string>

namespace poreflow::engine {

/// A parameter, scene field or input file is invalid. The message names what is wrong.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The simulation became unphysical (NaN, excessive overlap); the message names the particle,
/// the step and the likely cause.
class BlowUpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A checkpoint file is truncated, corrupted, or of an unknown version.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace poreflow::engine
