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

/// The state a run starts from is unphysical before any step: particles overlapping beyond the
/// limit (two at one point), or placed through a wall. The input, not the time step, is at fault.
class InitialStateError : public InputError {
 public:
  using InputError::InputError;
};

/// A packing did not come to rest (mean kinetic energy below its threshold) within the step limit.
class SettleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file could not be written (disk full, EIO, a directory in the way); the message names it.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A checkpoint file is truncated, corrupted, or of an unknown version.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace poreflow::engine
