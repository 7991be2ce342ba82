// What a run reports: counters, skipped records, damage found. Every tool returns one (STYLE.md §3);
// brief() is the human line on standard error, to_json() answers --json, exit_code() gives 0 or 4.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace auvkit::core {

struct Issue {
  std::string file;
  uint64_t offset = 0;
  std::string what;
};

class RunSummary {
 public:
  explicit RunSummary(std::string tool) : tool_(std::move(tool)) {}

  // Counters and facts in the order they were first set ("messages", "bytes", ...).
  void set(const std::string& key, nlohmann::ordered_json value);
  void add(const std::string& key, int64_t delta);
  // null when never set.
  nlohmann::ordered_json get(const std::string& key) const;

  // A skipped record or damaged region: counted, reported, exit code 4.
  void skipped(const std::string& file, uint64_t offset, const std::string& what, uint64_t count = 1);
  uint64_t skipped_count() const { return skipped_; }
  const std::vector<Issue>& issues() const { return issues_; }

  std::string brief() const;
  nlohmann::ordered_json to_json() const;
  ExitCode exit_code() const { return skipped_ > 0 ? ExitCode::kSkippedRecords : ExitCode::kSuccess; }

 private:
  std::string tool_;
  nlohmann::ordered_json fields_ = nlohmann::ordered_json::object();
  std::vector<Issue> issues_;
  uint64_t skipped_ = 0;
};

struct Invocation;
// Prints the summary as the conventions say: --json as JSON (standard output unless the tool's data goes
// there, then standard error), otherwise brief() and the issues on standard error unless -q.
// Returns summary.exit_code().
ExitCode report(const Invocation& inv, const RunSummary& summary, bool data_on_stdout);

}  // namespace auvkit::core
