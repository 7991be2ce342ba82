#include "testing/testing.h"

#include <cstdlib>
#include <random>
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

}  // namespace auvkit::testing
