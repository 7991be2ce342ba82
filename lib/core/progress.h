// A progress bar on standard error, shown only when standard error is a terminal and the run is not -q.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace auvkit::core {

class Progress {
 public:
  // enabled = false gives a silent Progress (tests, -q, pipes).
  Progress(std::string label, bool enabled);
  ~Progress();
  // Returns a Progress enabled when standard error is a terminal and !quiet.
  static Progress for_terminal(std::string label, bool quiet);

  // `done` of `total` units (bytes, pings); total 0 = unknown. Redraws at most 10 times a second.
  void update(uint64_t done, uint64_t total = 0);
  // Clears the line.
  void finish();
  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_draw_{};
  std::chrono::steady_clock::time_point start_;
};

}  // namespace auvkit::core
