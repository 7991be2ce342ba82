// Reading one object of a scenario file (JSON, comments allowed) with errors that name the file and the
// JSON path of the bad value: "mission.json: sensors[2].rate_hz: must be > 0, got -5".
//
//   sim::Config c(json, "mission.json", "sensors[2]");
//   double rate = c.number("rate_hz", 10.0, {.min = 0.0, .min_exclusive = true});
//   auto mount = c.child("mounting");
//   c.finish();   // throws on any key that was not read: a typo never silently falls back to a default
#pragma once

#include <Eigen/Core>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace auvkit::sim {

struct NumberRule {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
};

class Config {
 public:
  // `object` must outlive the Config. Throws core::InputError when it is not a JSON object.
  Config(const nlohmann::json& object, std::string file, std::string path);

  bool has(const std::string& key) const;
  double number(const std::string& key, double fallback, NumberRule rule = {});
  double number(const std::string& key, NumberRule rule = {});  // required
  int64_t integer(const std::string& key, int64_t fallback, NumberRule rule = {});
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key, const std::string& fallback);
  std::string string(const std::string& key);  // required
  // One of `choices` (the error lists them).
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& choices);
  Eigen::Vector3d vector3(const std::string& key, const Eigen::Vector3d& fallback);
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback);
  // A nested object (required, or absent -> empty object when optional()).
  Config child(const std::string& key);
  std::optional<Config> optional_child(const std::string& key);
  // Each element of an array of objects; an absent key is an empty array.
  std::vector<Config> children(const std::string& key);
  // The raw JSON value (marks the key read), or nullptr when absent.
  const nlohmann::json* raw(const std::string& key);

  // Throws core::InputError naming every key that was never read.
  void finish() const;
  // A core::InputError for this object: "<file>: <path>.<key>: <what>".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  const nlohmann::json& value(const std::string& key);
  std::string where(const std::string& key) const;

  const nlohmann::json* object_;
  std::string file_;
  std::string path_;
  std::set<std::string> read_;
  static const nlohmann::json kEmpty;
};

// Parses a scenario file's text (JSON with // and /* */ comments). Throws core::InputError with the line.
nlohmann::json parse_scenario_json(const std::string& text, const std::string& file);

}  // namespace auvkit::sim
