#pragma once
/// Bad user input (STYLE "Errors"): thrown with a message that names the
/// file, the key or line, what was expected and what was found. The CLI
/// prints it and exits with status 2.
#include <stdexcept>
#include <string>

namespace qcd::app {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

/// An output that cannot be written (a path under a file, no permission, a
/// full disk): the message names the path. The CLI prints it and exits 2.
class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& message) : std::runtime_error(message) {}
};

/// A command that ran but has no usable result (SPEC: exit status 3), e.g. a
/// synthesis whose starting gains cannot be evaluated: the message says why.
class NoResultError : public std::runtime_error {
 public:
  explicit NoResultError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace qcd::app
