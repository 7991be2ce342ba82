#include "testing/testing.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <system_error>

namespace auvkit::testing {
namespace {
std::filesystem::path env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return (v && *v) ? std::filesystem::path(v) : std::filesystem::path(fallback);
}
}  // namespace

std::filesystem::path shared_data_dir() { return env_or("AUVKIT_SHARED_DATA", AUVKIT_SHARED_DATA_DEFAULT); }

std::filesystem::path shared_data(const std::string& relative) {
  auto p = shared_data_dir() / relative;
  std::error_code ec;
  return std::filesystem::exists(p, ec) ? p : std::filesystem::path();
}

std::filesystem::path source_dir() { return env_or("AUVKIT_SOURCE_DIR", AUVKIT_SOURCE_DIR_DEFAULT); }
std::filesystem::path build_dir() { return env_or("AUVKIT_BUILD_DIR", AUVKIT_BUILD_DIR_DEFAULT); }

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string tool_path(const std::string& name) { return (build_dir() / "bin" / name).string(); }

CommandResult run_command(const std::string& shell_command) {
  TempDir dir;
  const auto out_path = dir / "stdout";
  const auto err_path = dir / "stderr";
  const std::string full = "bash -c " + shell_quote(shell_command) + " >" + shell_quote(out_path.string()) +
                           " 2>" + shell_quote(err_path.string()) + " </dev/null";
  int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  return r;
}

TempDir::TempDir() {
  std::random_device rd;
  for (;;) {
    auto p = std::filesystem::temp_directory_path() / ("auvkit-test-" + std::to_string(rd()));
    std::error_code ec;
    if (std::filesystem::create_directory(p, ec)) {
      path_ = p;
      return;
    }
  }
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string mutate_text(std::string v, std::mt19937& rng, std::string_view insertable) {
  if (v.empty()) return v;
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  switch (rng() % 4) {
    case 0:  // flip a few bytes
      for (int i = 0, n = 1 + static_cast<int>(pick(8)); i < n; ++i)
        v[pick(v.size())] = static_cast<char>(rng());
      break;
    case 1:  // truncate
      v.resize(pick(v.size()));
      break;
    case 2: {  // insert characters of the format
      const std::size_t at = pick(v.size());
      for (int i = 0, n = 1 + static_cast<int>(pick(16)); i < n && !insertable.empty(); ++i)
        v.insert(v.begin() + static_cast<long>(at), insertable[pick(insertable.size())]);
      break;
    }
    default: {  // delete a range
      const std::size_t at = pick(v.size());
      v.erase(at, std::min(v.size() - at, 1 + pick(32)));
    }
  }
  return v;
}

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace auvkit::testing
