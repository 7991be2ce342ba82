#include <gtest/gtest.h>

#include <fstream>

#include "core/cli.h"
#include "core/options.h"
#include "core/summary.h"
#include "testing/testing.h"

namespace auvkit::core {
namespace {

OptionTable sample_table() {
  OptionTable t;
  OptionSpec high;
  high.key = "detect.polar.high_fraction";
  high.flag = "high-fraction";
  high.type = OptionType::kDouble;
  high.default_value = "0.6";
  high.min = 0.0;
  high.max = 1.0;
  high.help = "seed threshold as a fraction of full scale";
  t.add(high);
  OptionSpec comp;
  comp.key = "compression";
  comp.flag = "compression";
  comp.type = OptionType::kChoice;
  comp.choices = {"none", "lz4", "zstd"};
  comp.default_value = "zstd";
  comp.help = "chunk compression";
  t.add(comp);
  t.value("chunk_size", "chunk-size", OptionType::kInt, "4194304", "chunk size", "bytes");
  return t;
}

TEST(OptionTable, DefaultsValidate) {
  auto t = sample_table();
  OptionValues v(t);
  EXPECT_DOUBLE_EQ(v.get_double("detect.polar.high_fraction"), 0.6);
  EXPECT_EQ(v.get_string("compression"), "zstd");
  EXPECT_EQ(v.get_int("chunk_size"), 4194304);
}

TEST(OptionTable, BadDefaultIsABugCaughtAtDeclaration) {
  OptionTable t;
  OptionSpec s;
  s.key = "x";
  s.type = OptionType::kInt;
  s.default_value = "7";
  s.max = 5;
  EXPECT_THROW(t.add(s), std::logic_error);
}

TEST(OptionValues, ValidationNamesFieldValueAndRule) {
  auto t = sample_table();
  OptionValues v(t);
  try {
    v.set("detect.polar.high_fraction", "1.4", OptionSource::kSet);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "detect.polar.high_fraction = 1.4, must be <= 1");
  }
  EXPECT_THROW(v.set("compression", "gzip", OptionSource::kSet), UsageError);
  EXPECT_THROW(v.set("nope", "1", OptionSource::kSet), UsageError);
  EXPECT_THROW(v.set("chunk_size", "12abc", OptionSource::kSet), UsageError);
}

TEST(OptionValues, CommandLineBeatsSetBeatsConfigWhateverTheOrder) {
  auto t = sample_table();
  testing::TempDir dir;
  const auto cfg = (dir / "run.cfg").string();
  std::ofstream(cfg) << "# campaign defaults\ncompression = lz4\nchunk_size = 1000\n[detect.polar]\nhigh_fraction = 0.7\n";
  ToolSpec spec;
  spec.name = "demo";
  spec.options = t;
  Invocation inv(spec.options);
  ASSERT_TRUE(parse_command_line(spec, {"--chunk-size", "2000", "--set", "chunk_size=3000", "--config", cfg, "in.auv"}, inv));
  EXPECT_EQ(inv.options.get_int("chunk_size"), 2000);  // dedicated flag wins
  EXPECT_EQ(inv.options.get_string("compression"), "lz4");  // config over default
  EXPECT_DOUBLE_EQ(inv.options.get_double("detect.polar.high_fraction"), 0.7);  // [section] prefix
  EXPECT_EQ(inv.inputs, std::vector<std::string>{"in.auv"});
  auto eff = inv.options.effective();
  EXPECT_EQ(eff.at("compression"), "lz4");
}

TEST(OptionValues, JsonConfigFlattensNestedObjects) {
  auto t = sample_table();
  testing::TempDir dir;
  const auto cfg = (dir / "run.json").string();
  std::ofstream(cfg) << R"({"detect": {"polar": {"high_fraction": 0.55}}, "chunk_size": 512})";
  OptionValues v(t);
  v.load_config_file(cfg);
  EXPECT_DOUBLE_EQ(v.get_double("detect.polar.high_fraction"), 0.55);
  EXPECT_EQ(v.get_int("chunk_size"), 512);
}

TEST(OptionValues, ConfigErrorNamesFileAndLine) {
  auto t = sample_table();
  testing::TempDir dir;
  const auto cfg = (dir / "bad.cfg").string();
  std::ofstream(cfg) << "compression = zstd\n\nchunk_size = -x\n";
  OptionValues v(t);
  try {
    v.load_config_file(cfg);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.cfg:3: chunk_size = -x"), std::string::npos) << e.what();
  }
}

TEST(CommandLine, NoInputMeansStandardInputAndUnknownFlagsAreUsageErrors) {
  ToolSpec spec;
  spec.name = "demo";
  spec.options = sample_table();
  Invocation inv(spec.options);
  ASSERT_TRUE(parse_command_line(spec, {"-q", "--json", "-o", "out.auv"}, inv));
  EXPECT_EQ(inv.inputs, std::vector<std::string>{"-"});
  EXPECT_TRUE(inv.quiet);
  EXPECT_TRUE(inv.json);
  EXPECT_EQ(inv.output, "out.auv");
  Invocation bad(spec.options);
  EXPECT_THROW(parse_command_line(spec, {"--frobnicate"}, bad), UsageError);
  Invocation twice(spec.options);
  EXPECT_THROW(parse_command_line(spec, {"-", "-"}, twice), UsageError);
  Invocation missing(spec.options);
  EXPECT_THROW(parse_command_line(spec, {"--chunk-size"}, missing), UsageError);
}

TEST(RunTool, MapsErrorsToExitCodes) {
  ToolSpec spec;
  spec.name = "demo";
  auto run = [&](auto body) { return run_tool(spec, std::vector<std::string>{"x"}, body); };
  EXPECT_EQ(run([](Invocation&) { return ExitCode::kSuccess; }), 0);
  EXPECT_EQ(run([](Invocation&) -> ExitCode { throw std::runtime_error("boom"); }), 1);
  EXPECT_EQ(run([](Invocation&) -> ExitCode { throw UsageError("bad"); }), 2);
  EXPECT_EQ(run([](Invocation&) -> ExitCode { throw InputError("f", 3, "bad"); }), 3);
  EXPECT_EQ(run([](Invocation&) { return ExitCode::kSkippedRecords; }), 4);
  EXPECT_EQ(run([](Invocation&) -> ExitCode { throw BrokenPipe(); }), 0);
  EXPECT_EQ(run_tool(spec, std::vector<std::string>{"--bogus"}, [](Invocation&) { return ExitCode::kSuccess; }), 2);
}

TEST(RunSummary, SkippedRecordsGiveExitCodeFourAndJson) {
  RunSummary s("demo");
  s.set("messages", 10);
  EXPECT_EQ(s.exit_code(), ExitCode::kSuccess);
  s.skipped("a.auv", 1234, "chunk CRC mismatch", 3);
  EXPECT_EQ(s.exit_code(), ExitCode::kSkippedRecords);
  auto j = s.to_json();
  EXPECT_EQ(j["skipped"], 3);
  EXPECT_EQ(j["issues"][0]["offset"], 1234);
  EXPECT_EQ(j["messages"], 10);
  EXPECT_NE(s.brief().find("skipped=3"), std::string::npos);
}

}  // namespace
}  // namespace auvkit::core
