#pragma once
// Exceptions thrown on invalid input. Each names the offending field so that
// a user can find it without a debugger.

#include <stdexcept>
#include <string>

namespace turboadmm {

// A problem, scenario or settings value was rejected. `field()` is a path such as
// "agents[3].Q" or "settings.max_iterations"; what() reads "agents[3].Q: <message>".
class InvalidInputError : public std::invalid_argument {
 public:
  InvalidInputError(std::string field, const std::string& message)
      : std::invalid_argument(field.empty() ? message : field + ": " + message),
        field_(std::move(field)) {}
  const std::string& field() const noexcept { return field_; }

 protected:
  struct FullMessage {};
  InvalidInputError(FullMessage, std::string field, const std::string& what)
      : std::invalid_argument(what), field_(std::move(field)) {}

 private:
  std::string field_;
};

// A file could not be read or parsed. what() reads "file:line (field): message";
// `line()` is 1-based, 0 when unknown.
class ParseError : public InvalidInputError {
 public:
  ParseError(const std::string& file, int line, const std::string& field,
             const std::string& message)
      : InvalidInputError(FullMessage{}, field, compose(file, line, field, message)),
        file_(file),
        line_(line) {}
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }

 private:
  static std::string compose(const std::string& file, int line, const std::string& field,
                             const std::string& message) {
    std::string where = file.empty() ? "<input>" : file;
    if (line > 0) where += ":" + std::to_string(line);
    return where + (field.empty() ? "" : " (" + field + ")") + ": " + message;
  }
  std::string file_;
  int line_;
};

// A solver that exists in the API cannot run here: its library is missing or it needs a
// licence that is not present (MOSEK). what() reads "<solver>: <reason>".
class SolverUnavailableError : public std::runtime_error {
 public:
  SolverUnavailableError(std::string solver, const std::string& reason)
      : std::runtime_error(solver + ": " + reason), solver_(std::move(solver)) {}
  const std::string& solver() const noexcept { return solver_; }

 private:
  std::string solver_;
};

}  // namespace turboadmm
