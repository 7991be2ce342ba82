// Errors and exit codes shared by every tool (DESIGN.md, "Conventions every tool follows").
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace auvkit::core {

// Process exit codes of every auvkit tool.
enum class ExitCode : int {
  kSuccess = 0,
  kFailure = 1,       // an internal or environment failure (disk full, bug)
  kUsage = 2,         // bad command line or options
  kBadInput = 3,      // input unreadable from the start or damaged; message names file, offset, what
  kSkippedRecords = 4 // finished, but some records were skipped (counted in the summary)
};

// Bad input: names the file, the byte offset and/or record when known, and what was wrong.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::optional<uint64_t> offset, std::string what,
             std::optional<uint64_t> record = std::nullopt);

  const std::string& file() const { return file_; }
  std::optional<uint64_t> offset() const { return offset_; }
  std::optional<uint64_t> record() const { return record_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string file_;
  std::optional<uint64_t> offset_;
  std::optional<uint64_t> record_;
  std::string detail_;
};

// A wrong option, argument or parameter value. The message names the option, the value and the rule.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writing failed (disk full, permission). Mapped to ExitCode::kFailure.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The consumer closed the pipe we write to (`| head`): the tool ends quietly with success.
class BrokenPipe : public std::runtime_error {
 public:
  BrokenPipe() : std::runtime_error("broken pipe") {}
};

}  // namespace auvkit::core
