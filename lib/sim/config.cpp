#include "sim/config.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace auvkit::sim {

const nlohmann::json Config::kEmpty = nlohmann::json::object();

Config::Config(const nlohmann::json& object, std::string file, std::string path)
    : object_(&object), file_(std::move(file)), path_(std::move(path)) {
  if (!object.is_object()) {
    throw core::InputError(file_, std::nullopt,
                           (path_.empty() ? std::string("scenario") : path_) + ": must be a JSON object, got " +
                               object.type_name());
  }
}

std::string Config::where(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void Config::fail(const std::string& key, const std::string& what) const {
  throw core::InputError(file_, std::nullopt, where(key) + ": " + what);
}

bool Config::has(const std::string& key) const { return object_->contains(key); }

const nlohmann::json& Config::value(const std::string& key) {
  read_.insert(key);
  return object_->at(key);
}

const nlohmann::json* Config::raw(const std::string& key) {
  if (!has(key)) return nullptr;
  return &value(key);
}

namespace {
std::string format_number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

double Config::number(const std::string& key, NumberRule rule) {
  if (!has(key)) fail(key, "required number is missing");
  const auto& v = value(key);
  if (!v.is_number()) fail(key, std::string("must be a number, got ") + v.type_name());
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(key, "must be finite");
  if (x < rule.min || (rule.min_exclusive && x == rule.min)) {
    fail(key, "must be " + std::string(rule.min_exclusive ? "> " : ">= ") + format_number(rule.min) + ", got " +
                  format_number(x));
  }
  if (x > rule.max) fail(key, "must be <= " + format_number(rule.max) + ", got " + format_number(x));
  return x;
}

double Config::number(const std::string& key, double fallback, NumberRule rule) {
  return has(key) ? number(key, rule) : fallback;
}

int64_t Config::integer(const std::string& key, int64_t fallback, NumberRule rule) {
  if (!has(key)) return fallback;
  const double x = number(key, rule);
  if (x != std::floor(x) || std::fabs(x) > 9.007199254740992e15) fail(key, "must be an integer, got " + format_number(x));
  return static_cast<int64_t>(x);
}

bool Config::boolean(const std::string& key, bool fallback) {
  if (!has(key)) return fallback;
  const auto& v = value(key);
  if (!v.is_boolean()) fail(key, std::string("must be true or false, got ") + v.type_name());
  return v.get<bool>();
}

std::string Config::string(const std::string& key) {
  if (!has(key)) fail(key, "required string is missing");
  const auto& v = value(key);
  if (!v.is_string()) fail(key, std::string("must be a string, got ") + v.type_name());
  return v.get<std::string>();
}

std::string Config::string(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}

std::string Config::choice(const std::string& key, const std::string& fallback,
                           const std::vector<std::string>& choices) {
  const std::string s = string(key, fallback);
  for (const auto& c : choices) {
    if (c == s) return s;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "must be one of " + list + "; got \"" + s + "\"");
}

Eigen::Vector3d Config::vector3(const std::string& key, const Eigen::Vector3d& fallback) {
  if (!has(key)) return fallback;
  const auto& v = value(key);
  if (!v.is_array() || v.size() != 3) fail(key, "must be an array of 3 numbers");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) fail(key, "must be an array of 3 finite numbers");
    out[i] = v[i].get<double>();
  }
  return out;
}

std::vector<double> Config::numbers(const std::string& key, const std::vector<double>& fallback) {
  if (!has(key)) return fallback;
  const auto& v = value(key);
  if (!v.is_array()) fail(key, std::string("must be an array of numbers, got ") + v.type_name());
  std::vector<double> out;
  for (const auto& e : v) {
    if (!e.is_number() || !std::isfinite(e.get<double>())) fail(key, "must be an array of finite numbers");
    out.push_back(e.get<double>());
  }
  return out;
}

Config Config::child(const std::string& key) {
  if (!has(key)) fail(key, "required object is missing");
  return Config(value(key), file_, where(key));
}

std::optional<Config> Config::optional_child(const std::string& key) {
  if (!has(key)) return std::nullopt;
  return child(key);
}

std::vector<Config> Config::children(const std::string& key) {
  std::vector<Config> out;
  if (!has(key)) return out;
  const auto& v = value(key);
  if (!v.is_array()) fail(key, std::string("must be an array of objects, got ") + v.type_name());
  for (std::size_t i = 0; i < v.size(); ++i) out.emplace_back(v[i], file_, where(key) + "[" + std::to_string(i) + "]");
  return out;
}

void Config::finish() const {
  std::string unknown;
  for (const auto& [key, _] : object_->items()) {
    if (!read_.count(key)) unknown += (unknown.empty() ? "" : ", ") + where(key);
  }
  if (!unknown.empty()) throw core::InputError(file_, std::nullopt, "unknown key(s): " + unknown);
}

nlohmann::json parse_scenario_json(const std::string& text, const std::string& file) {
  try {
    return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw core::InputError(file, e.byte > 0 ? std::optional<uint64_t>(e.byte - 1) : std::nullopt,
                           std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace auvkit::sim
