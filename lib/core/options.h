// Options declared once. One OptionTable drives the command line, the config file, --set key=value,
// --help, --help-json, the docs, and the options echoed into the output's metadata (STYLE.md §2).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace auvkit::core {

enum class OptionType { kBool, kInt, kDouble, kString, kChoice };

struct OptionSpec {
  std::string key{};       // config / --set name, dotted: "chunk_size", "detect.polar.high_fraction"
  std::string flag{};      // long command-line flag without dashes ("chunk-size"); empty = config only
  char short_flag = 0;     // e.g. 'c'; 0 = none
  OptionType type = OptionType::kString;
  std::string default_value{};  // as text; empty string with kString means "unset"
  std::string help{};
  std::string unit{};         // "m", "s", "ns", "bytes", ...; empty when unitless
  std::optional<double> min{};  // inclusive bounds for kInt / kDouble
  std::optional<double> max{};
  std::vector<std::string> choices{};  // for kChoice
  bool repeatable = false;           // given several times, values accumulate (get_list)
};

// Where a value came from, lowest to highest precedence.
enum class OptionSource { kDefault, kConfigFile, kSet, kCommandLine };

class OptionTable {
 public:
  OptionTable& add(OptionSpec spec);
  // Shorthands for the common shapes.
  OptionTable& flag(std::string key, std::string flag, char short_flag, std::string help);
  OptionTable& value(std::string key, std::string flag, OptionType type, std::string default_value,
                     std::string help, std::string unit = {});

  const std::vector<OptionSpec>& specs() const { return specs_; }
  const OptionSpec* find_key(const std::string& key) const;
  const OptionSpec* find_flag(const std::string& flag) const;
  const OptionSpec* find_short(char c) const;

  // "--chunk-size BYTES   Chunk size before compression (default 4194304, bytes)" lines.
  std::string help_text() const;
  nlohmann::json to_json() const;

 private:
  std::vector<OptionSpec> specs_;
};

// Values for one run. Every set() is checked against its spec: a UsageError names key, value and rule.
class OptionValues {
 public:
  explicit OptionValues(const OptionTable& table);

  void set(const std::string& key, const std::string& value, OptionSource source);
  // "key=value" as given to --set.
  void set_assignment(const std::string& assignment, OptionSource source);
  // Config file: "key = value" lines, "# comments", "[section]" prefixes keys with "section.";
  // a file starting with '{' is JSON whose nested objects flatten to dotted keys.
  void load_config_file(const std::string& path);

  bool has(const std::string& key) const;  // set to a non-empty value (by default or later)
  std::string get_string(const std::string& key) const;
  int64_t get_int(const std::string& key) const;
  double get_double(const std::string& key) const;
  bool get_bool(const std::string& key) const;
  // Every value of a repeatable option, in the order given (empty when never given).
  std::vector<std::string> get_list(const std::string& key) const;
  OptionSource source(const std::string& key) const;

  // Every option's effective value, for the output's metadata and --json.
  std::map<std::string, std::string> effective() const;

 private:
  const OptionSpec& spec(const std::string& key) const;
  const OptionTable* table_;
  std::map<std::string, std::pair<std::string, OptionSource>> values_;
  std::map<std::string, std::vector<std::string>> lists_;
};

// Checks `value` against `spec`; returns an error message naming key, value and rule, or empty.
std::string validate_option(const OptionSpec& spec, const std::string& value);

}  // namespace auvkit::core
