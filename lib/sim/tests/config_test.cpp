#include "sim/config.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace auvkit::sim {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ReadsValuesAndDefaults) {
  const auto j = parse_scenario_json(R"({ // a comment
      "rate_hz": 5, "name": "dvl", "on": true, "lever_arm_m": [1, 2, 3], /* block */ "list": [1.5, 2.5],
      "sub": {"x": 1}})", "s.json");
  Config c(j, "s.json", "sensors[0]");
  EXPECT_EQ(c.number("rate_hz", 1.0), 5.0);
  EXPECT_EQ(c.number("missing", 7.0), 7.0);
  EXPECT_EQ(c.string("name"), "dvl");
  EXPECT_TRUE(c.boolean("on", false));
  EXPECT_EQ(c.vector3("lever_arm_m", Eigen::Vector3d::Zero()), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(c.numbers("list", {}), (std::vector<double>{1.5, 2.5}));
  Config sub = c.child("sub");
  EXPECT_EQ(sub.integer("x", 0), 1);
  EXPECT_NO_THROW(sub.finish());
  EXPECT_NO_THROW(c.finish());
}

TEST(Config, ErrorsNameTheFileAndThePath) {
  const auto j = parse_scenario_json(R"({"rate_hz": -5, "kind": "x", "typo_key": 1, "n": 1.5})", "m.json");
  Config c(j, "m.json", "sensors[2]");
  EXPECT_NE(error_of([&] { c.number("rate_hz", 1.0, {.min = 0.0, .min_exclusive = true}); })
                .find("m.json: sensors[2].rate_hz: must be > 0, got -5"),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.choice("kind", "a", {"a", "b"}); }).find("must be one of a, b; got \"x\""),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.integer("n", 0); }).find("must be an integer"), std::string::npos);
  EXPECT_NE(error_of([&] { c.string("absent"); }).find("sensors[2].absent: required string is missing"),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.finish(); }).find("unknown key(s): sensors[2].typo_key"), std::string::npos);
}

TEST(Config, BadJsonNamesTheFile) {
  EXPECT_NE(error_of([] { parse_scenario_json("{\"a\": }", "bad.json"); }).find("bad.json"), std::string::npos);
  EXPECT_NE(error_of([] { Config c(nlohmann::json::array(), "f.json", "world"); }).find("world: must be a JSON object"),
            std::string::npos);
}

}  // namespace
}  // namespace auvkit::sim
