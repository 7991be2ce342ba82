#include "core/summary.h"

#include <iostream>

#include "core/cli.h"

namespace auvkit::core {

void RunSummary::set(const std::string& key, nlohmann::ordered_json value) { fields_[key] = std::move(value); }

void RunSummary::add(const std::string& key, int64_t delta) {
  auto& v = fields_[key];
  v = (v.is_number() ? v.get<int64_t>() : 0) + delta;
}

nlohmann::ordered_json RunSummary::get(const std::string& key) const {
  auto it = fields_.find(key);
  return it == fields_.end() ? nlohmann::ordered_json() : *it;
}

void RunSummary::skipped(const std::string& file, uint64_t offset, const std::string& what, uint64_t count) {
  skipped_ += count;
  // Keep the first hundred issues; the count covers all of them.
  if (issues_.size() < 100) issues_.push_back({file, offset, what});
}

std::string RunSummary::brief() const {
  std::string s = tool_ + ":";
  for (auto it = fields_.begin(); it != fields_.end(); ++it) {
    if (it->is_structured()) continue;
    s += " " + it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump());
  }
  if (skipped_) s += " skipped=" + std::to_string(skipped_);
  return s;
}

nlohmann::ordered_json RunSummary::to_json() const {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  j["tool"] = tool_;
  j.update(fields_);
  j["skipped"] = skipped_;
  nlohmann::ordered_json issues = nlohmann::ordered_json::array();
  for (const auto& i : issues_) issues.push_back({{"file", i.file}, {"offset", i.offset}, {"what", i.what}});
  j["issues"] = issues;
  j["exit_code"] = static_cast<int>(exit_code());
  return j;
}

ExitCode report(const Invocation& inv, const RunSummary& summary, bool data_on_stdout) {
  if (inv.json) {
    (data_on_stdout ? std::cerr : std::cout) << summary.to_json().dump() << "\n";
  } else if (!inv.quiet) {
    for (const auto& i : summary.issues()) std::cerr << inv.tool << ": " << i.file << ": at byte " << i.offset << ": " << i.what << "\n";
    std::cerr << summary.brief() << "\n";
  }
  return summary.exit_code();
}

}  // namespace auvkit::core
