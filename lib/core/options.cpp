#include "core/options.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"

namespace auvkit::core {
namespace {

std::string trim(const std::string& s) {
  size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

const char* type_name(OptionType t) {
  switch (t) {
    case OptionType::kBool: return "bool";
    case OptionType::kInt: return "int";
    case OptionType::kDouble: return "number";
    case OptionType::kString: return "string";
    case OptionType::kChoice: return "choice";
  }
  return "?";
}

std::optional<bool> parse_bool(const std::string& v) {
  if (v == "1" || v == "true" || v == "yes" || v == "on") return true;
  if (v == "0" || v == "false" || v == "no" || v == "off") return false;
  return std::nullopt;
}

std::string format_bound(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void flatten_json(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) {
      flatten_json(*it, key, out);
    } else if (it->is_string()) {
      out.emplace_back(key, it->get<std::string>());
    } else {
      out.emplace_back(key, it->dump());
    }
  }
}

}  // namespace

std::string validate_option(const OptionSpec& spec, const std::string& value) {
  auto fail = [&](const std::string& rule) { return spec.key + " = " + value + ", " + rule; };
  switch (spec.type) {
    case OptionType::kBool:
      if (!parse_bool(value)) return fail("must be true or false");
      return {};
    case OptionType::kInt: {
      errno = 0;
      char* end = nullptr;
      long long v = std::strtoll(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0' || errno == ERANGE) return fail("must be an integer");
      if (spec.min && v < *spec.min) return fail("must be >= " + format_bound(*spec.min));
      if (spec.max && v > *spec.max) return fail("must be <= " + format_bound(*spec.max));
      return {};
    }
    case OptionType::kDouble: {
      char* end = nullptr;
      double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !std::isfinite(v)) return fail("must be a finite number");
      if (spec.min && v < *spec.min) return fail("must be >= " + format_bound(*spec.min));
      if (spec.max && v > *spec.max) return fail("must be <= " + format_bound(*spec.max));
      return {};
    }
    case OptionType::kChoice: {
      for (const auto& c : spec.choices)
        if (c == value) return {};
      std::string list;
      for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
      return fail("must be one of: " + list);
    }
    case OptionType::kString:
      return {};
  }
  return {};
}

OptionTable& OptionTable::add(OptionSpec spec) {
  if (find_key(spec.key)) throw std::logic_error("option declared twice: " + spec.key);
  if (!spec.default_value.empty() || spec.type != OptionType::kString) {
    std::string err = validate_option(spec, spec.default_value);
    // A default that fails its own rule is a bug in the table, not a user error.
    if (!err.empty()) throw std::logic_error("bad default: " + err);
  }
  specs_.push_back(std::move(spec));
  return *this;
}

OptionTable& OptionTable::flag(std::string key, std::string flag, char short_flag, std::string help) {
  OptionSpec s;
  s.key = std::move(key);
  s.flag = std::move(flag);
  s.short_flag = short_flag;
  s.type = OptionType::kBool;
  s.default_value = "false";
  s.help = std::move(help);
  return add(std::move(s));
}

OptionTable& OptionTable::value(std::string key, std::string flag, OptionType type, std::string default_value,
                                std::string help, std::string unit) {
  OptionSpec s;
  s.key = std::move(key);
  s.flag = std::move(flag);
  s.type = type;
  s.default_value = std::move(default_value);
  s.help = std::move(help);
  s.unit = std::move(unit);
  return add(std::move(s));
}

const OptionSpec* OptionTable::find_key(const std::string& key) const {
  for (const auto& s : specs_)
    if (s.key == key) return &s;
  return nullptr;
}

const OptionSpec* OptionTable::find_flag(const std::string& flag) const {
  for (const auto& s : specs_)
    if (!s.flag.empty() && s.flag == flag) return &s;
  return nullptr;
}

const OptionSpec* OptionTable::find_short(char c) const {
  for (const auto& s : specs_)
    if (s.short_flag == c) return &s;
  return nullptr;
}

std::string OptionTable::help_text() const {
  std::ostringstream os;
  for (const auto& s : specs_) {
    std::string left = "  ";
    if (s.short_flag) left += std::string("-") + s.short_flag + ", ";
    if (!s.flag.empty()) {
      left += "--" + s.flag;
    } else {
      left += "--set " + s.key + "=";
    }
    if (s.type != OptionType::kBool) {
      if (s.type == OptionType::kChoice) {
        std::string c;
        for (const auto& x : s.choices) c += (c.empty() ? "" : "|") + x;
        left += " " + c;
      } else {
        std::string metavar = s.unit.empty() ? type_name(s.type) : s.unit;
        for (auto& ch : metavar) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
        left += " " + metavar;
      }
    }
    if (left.size() < 30) left.resize(30, ' ');
    else left += "  ";
    os << left << s.help;
    if (s.type != OptionType::kBool && !s.default_value.empty()) {
      // A unit after the default reads well for numbers ("4194304 bytes"), not for placeholders ("FILE").
      const bool numeric = s.type == OptionType::kInt || s.type == OptionType::kDouble;
      os << " (default " << s.default_value << (numeric && !s.unit.empty() ? " " + s.unit : "") << ")";
    }
    os << "\n";
  }
  return os.str();
}

nlohmann::json OptionTable::to_json() const {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& s : specs_) {
    nlohmann::json o{{"key", s.key}, {"type", type_name(s.type)}, {"default", s.default_value}, {"help", s.help}};
    if (!s.flag.empty()) o["flag"] = "--" + s.flag;
    if (s.short_flag) o["short"] = std::string("-") + s.short_flag;
    if (!s.unit.empty()) o["unit"] = s.unit;
    if (s.min) o["min"] = *s.min;
    if (s.max) o["max"] = *s.max;
    if (!s.choices.empty()) o["choices"] = s.choices;
    arr.push_back(std::move(o));
  }
  return arr;
}

OptionValues::OptionValues(const OptionTable& table) : table_(&table) {
  for (const auto& s : table.specs()) values_[s.key] = {s.default_value, OptionSource::kDefault};
}

const OptionSpec& OptionValues::spec(const std::string& key) const {
  const OptionSpec* s = table_->find_key(key);
  if (!s) throw UsageError("unknown option '" + key + "'");
  return *s;
}

void OptionValues::set(const std::string& key, const std::string& value, OptionSource source) {
  const OptionSpec& s = spec(key);
  std::string err = validate_option(s, value);
  if (!err.empty()) throw UsageError(err);
  if (s.repeatable) {
    lists_[key].push_back(value);
    values_[key] = {value, source};
    return;
  }
  auto& slot = values_[key];
  // A config file never overrides the command line, whatever order they were given in.
  if (static_cast<int>(source) < static_cast<int>(slot.second)) return;
  slot = {s.type == OptionType::kBool ? (*parse_bool(value) ? "true" : "false") : value, source};
}

void OptionValues::set_assignment(const std::string& assignment, OptionSource source) {
  auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw UsageError("--set expects key=value, got '" + assignment + "'");
  }
  set(trim(assignment.substr(0, eq)), trim(assignment.substr(eq + 1)), source);
}

void OptionValues::load_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, std::nullopt, "cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  std::string first = trim(text);
  if (!first.empty() && first[0] == '{') {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(path, e.byte, std::string("config file is not valid JSON: ") + e.what());
    }
    std::vector<std::pair<std::string, std::string>> flat;
    flatten_json(j, "", flat);
    for (const auto& [k, v] : flat) {
      try {
        set(k, v, OptionSource::kConfigFile);
      } catch (const UsageError& e) {
        throw UsageError(path + ": " + e.what());
      }
    }
    return;
  }
  std::string section;
  std::istringstream lines(text);
  std::string line;
  for (int lineno = 1; std::getline(lines, line); ++lineno) {
    auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = trim(line);
    if (line.empty()) continue;
    if (line.front() == '[' && line.back() == ']') {
      section = trim(line.substr(1, line.size() - 2));
      continue;
    }
    auto eq = line.find('=');
    if (eq == std::string::npos) {
      throw UsageError(path + ":" + std::to_string(lineno) + ": expected key = value, got '" + line + "'");
    }
    std::string key = trim(line.substr(0, eq));
    std::string value = trim(line.substr(eq + 1));
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
    if (!section.empty()) key = section + "." + key;
    try {
      set(key, value, OptionSource::kConfigFile);
    } catch (const UsageError& e) {
      throw UsageError(path + ":" + std::to_string(lineno) + ": " + e.what());
    }
  }
}

bool OptionValues::has(const std::string& key) const {
  spec(key);
  auto it = values_.find(key);
  return it != values_.end() && !it->second.first.empty();
}

std::string OptionValues::get_string(const std::string& key) const {
  spec(key);
  return values_.at(key).first;
}

int64_t OptionValues::get_int(const std::string& key) const {
  const OptionSpec& s = spec(key);
  if (s.type != OptionType::kInt) throw std::logic_error("option " + key + " is not an int");
  return std::strtoll(values_.at(key).first.c_str(), nullptr, 10);
}

double OptionValues::get_double(const std::string& key) const {
  const OptionSpec& s = spec(key);
  if (s.type != OptionType::kDouble && s.type != OptionType::kInt) {
    throw std::logic_error("option " + key + " is not a number");
  }
  return std::strtod(values_.at(key).first.c_str(), nullptr);
}

bool OptionValues::get_bool(const std::string& key) const {
  const OptionSpec& s = spec(key);
  if (s.type != OptionType::kBool) throw std::logic_error("option " + key + " is not a bool");
  return values_.at(key).first == "true";
}

std::vector<std::string> OptionValues::get_list(const std::string& key) const {
  const OptionSpec& s = spec(key);
  if (!s.repeatable) throw std::logic_error("option " + key + " is not repeatable");
  auto it = lists_.find(key);
  return it == lists_.end() ? std::vector<std::string>{} : it->second;
}

OptionSource OptionValues::source(const std::string& key) const {
  spec(key);
  return values_.at(key).second;
}

std::map<std::string, std::string> OptionValues::effective() const {
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : values_) out[k] = v.first;
  for (const auto& [k, list] : lists_) {
    std::string joined;
    for (const auto& x : list) joined += (joined.empty() ? "" : ",") + x;
    out[k] = joined;
  }
  return out;
}

}  // namespace auvkit::core
