#include "core/progress.h"

#include <cstdio>

#include "core/cli.h"

namespace auvkit::core {

Progress::Progress(std::string label, bool enabled)
    : label_(std::move(label)), enabled_(enabled), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

Progress Progress::for_terminal(std::string label, bool quiet) {
  return Progress(std::move(label), !quiet && stderr_is_terminal());
}

void Progress::update(uint64_t done, uint64_t total) {
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  drawn_ = true;
  double secs = std::chrono::duration<double>(now - start_).count();
  if (total > 0) {
    double f = static_cast<double>(done) / static_cast<double>(total);
    if (f > 1) f = 1;
    int width = 30;
    int filled = static_cast<int>(f * width);
    std::string bar(filled, '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r%s [%s] %5.1f%% %6.1fs", label_.c_str(), bar.c_str(), 100 * f, secs);
  } else {
    std::fprintf(stderr, "\r%s %llu %6.1fs", label_.c_str(), static_cast<unsigned long long>(done), secs);
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (enabled_ && drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
  drawn_ = false;
}

}  // namespace auvkit::core
