// Test helpers: locating shared data and the build tree, temporary directories.
#pragma once

#include <filesystem>
#include <random>
#include <string>
#include <string_view>

namespace auvkit::testing {

// ../shared/data of the checkout, or $AUVKIT_SHARED_DATA.
std::filesystem::path shared_data_dir();
// Path of a file under the shared data; empty when absent (then the test skips with AUVKIT_SKIP_IF_ABSENT).
std::filesystem::path shared_data(const std::string& relative);
std::filesystem::path source_dir();
std::filesystem::path build_dir();
// Runs a shell command (bash -c), capturing standard output and standard error.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
CommandResult run_command(const std::string& shell_command);
// Path of a built tool: build_dir()/bin/<name>.
std::string tool_path(const std::string& name);
// Single-quoted for the shell.
std::string shell_quote(const std::string& s);

// The fuzz harnesses' corpus tests (lib/*/tests/*_fuzz_test.cpp): one random damage to a text input, the
// kind a fuzzer tries first: a few bytes flipped, a truncation, a run of characters from `insertable`
// inserted (digits, signs, separators of the format), or a range deleted.
std::string mutate_text(std::string text, std::mt19937& rng, std::string_view insertable);
// A whole file as bytes ("" when it cannot be read).
std::string read_text_file(const std::filesystem::path& path);

// A fresh directory removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace auvkit::testing

// Skips the current test, naming the missing file, when shared data is not on this machine.
#define AUVKIT_REQUIRE_SHARED(path_var, relative)                                               \
  const auto path_var = ::auvkit::testing::shared_data(relative);                               \
  if (path_var.empty()) {                                                                       \
    GTEST_SKIP() << "shared data absent: " << (::auvkit::testing::shared_data_dir() / relative) \
                 << " (set AUVKIT_SHARED_DATA to the shared/data folder)";                      \
  }
