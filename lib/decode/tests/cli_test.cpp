// The sonar-decode tool as users run it (the built binary, testing::build_dir()/bin): exit codes 0, 2, 3
// and 4, pipes, --list, and the output read back with the streamed reader. Sample data: data-samples/nav
// (300 GNSS fixes and 297 depths: `wc -l` minus the header lines).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "auvkit/nav.pb.h"
#include "core/io.h"
#include "decode/decoder.h"
#include "log/mcap.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

using testing::run_command;
using testing::shell_quote;

std::string tool() { return shell_quote(testing::tool_path("sonar-decode")); }
std::string sample(const char* name) { return (testing::source_dir() / "data-samples/nav" / name).string(); }
std::string gnss() { return sample("2022.05.30_201358_gnss.txt"); }
std::string sonar() { return sample("2022.05.30_201358_sonar.txt"); }

struct ReadBack {
  std::map<std::string, uint64_t> topics;
  std::vector<uint64_t> times;
  std::map<std::string, std::map<std::string, std::string>> metadata;
  std::optional<PositionFix> first_fix;
  bool complete = false;
};

ReadBack read_back(const std::filesystem::path& path) {
  ReadBack r;
  auto src = core::open_file_source(path.string());
  log::StreamReader reader(*src);
  while (auto rec = reader.next_record()) {
    if (auto* m = std::get_if<log::Message>(&*rec)) {
      const auto& ch = reader.channels().at(m->channel_id);
      ++r.topics[ch.topic];
      r.times.push_back(m->log_time);
      if (ch.topic == "/nav/fix" && !r.first_fix) {
        PositionFix f;
        EXPECT_TRUE(f.ParseFromArray(m->data.data(), static_cast<int>(m->data.size())));
        r.first_fix = f;
      }
    } else if (auto* md = std::get_if<log::Metadata>(&*rec)) {
      r.metadata[md->name] = md->metadata;
    }
  }
  EXPECT_FALSE(reader.damage()) << log::to_string(*reader.damage());
  r.complete = reader.complete();
  return r;
}

class SonarDecodeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(testing::tool_path("sonar-decode")))
        << testing::tool_path("sonar-decode");
    ASSERT_TRUE(std::filesystem::exists(gnss())) << gnss();
  }
  testing::TempDir dir_;
};

TEST_F(SonarDecodeCli, SessionOfTwoFilesDecodesIntoOneFileWithMissionMountingsAndProvenance) {
  const auto out = dir_ / "session.auv";
  auto r = run_command(tool() + " " + shell_quote(gnss()) + " " + shell_quote(sonar()) + " -o " +
                       shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("300 records, 0 skipped"), std::string::npos) << r.err;
  const auto back = read_back(out);
  EXPECT_TRUE(back.complete);
  EXPECT_EQ(back.topics.at("/nav/fix"), 300u);
  EXPECT_EQ(back.topics.at("/nav/location"), 300u);  // the foxglove.LocationFix mirror
  EXPECT_EQ(back.topics.at("/sonar/profile/sbes"), 297u);
  EXPECT_TRUE(std::is_sorted(back.times.begin(), back.times.end())) << "inputs not interleaved by time";
  // The origin is the first fix: line 2 of the GNSS file, 48.4788570000 N, -68.5146746670 E, 20.900 m.
  ASSERT_TRUE(back.metadata.count("auvkit.mission"));
  const auto mission = msg::MissionMetadata::from_metadata(back.metadata.at("auvkit.mission"));
  EXPECT_DOUBLE_EQ(mission.origin_lat_deg, 48.4788570000);
  EXPECT_DOUBLE_EQ(mission.origin_lon_deg, -68.5146746670);
  EXPECT_DOUBLE_EQ(mission.origin_height_m, 20.9);
  ASSERT_TRUE(back.metadata.count("auvkit.mounting.gnss"));
  ASSERT_TRUE(back.metadata.count("auvkit.mounting.sbes"));
  const auto sbes =
      msg::SensorMounting::from_metadata("auvkit.mounting.sbes", back.metadata.at("auvkit.mounting.sbes"));
  EXPECT_NEAR(sbes.pitch_rad, -1.5707963267948966, 1e-12);
  ASSERT_TRUE(back.metadata.count("auvkit.provenance.0"));
  const auto prov = msg::Provenance::from_metadata(back.metadata.at("auvkit.provenance.0"));
  EXPECT_EQ(prov.tool, "sonar-decode");
  ASSERT_EQ(prov.inputs.size(), 2u);
  EXPECT_EQ(prov.inputs[0].size_bytes, 20162u);  // stat -c%s data-samples/nav/2022.05.30_201358_gnss.txt
  EXPECT_EQ(prov.options.at("nav.nmea.fixes"), "auto");
}

TEST_F(SonarDecodeCli, OriginOptionAndMountingOverrideWhatTheDataSays) {
  const auto out = dir_ / "o.auv";
  auto r = run_command(tool() + " " + shell_quote(sonar()) + " " + shell_quote(gnss()) +
                       " --origin 48.5,-68.5,1.5 --mounting sbes=0.5,0,0.3,0,-90,0 --location=false -q -o " +
                       shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // -q
  const auto back = read_back(out);
  EXPECT_EQ(back.topics.count("/nav/location"), 0u);
  const auto mission = msg::MissionMetadata::from_metadata(back.metadata.at("auvkit.mission"));
  EXPECT_DOUBLE_EQ(mission.origin_lat_deg, 48.5);
  EXPECT_DOUBLE_EQ(mission.origin_height_m, 1.5);
  const auto sbes =
      msg::SensorMounting::from_metadata("auvkit.mounting.sbes", back.metadata.at("auvkit.mounting.sbes"));
  EXPECT_DOUBLE_EQ(sbes.x_m, 0.5);
  EXPECT_DOUBLE_EQ(sbes.z_m, 0.3);
  EXPECT_EQ(sbes.extra.count("lever_arm"), 0u);  // known now
}

TEST_F(SonarDecodeCli, PipeInAndOutGivesTheSameMessages) {
  const auto out = dir_ / "pipe.auv";
  auto r = run_command("cat " + shell_quote(gnss()) + " | " + tool() + " > " + shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto back = read_back(out);
  EXPECT_EQ(back.topics.at("/nav/fix"), 300u);
}

TEST_F(SonarDecodeCli, DamagedLinesExitFourKeepEveryGoodRecordAndNameTheLine) {
  const auto damaged = dir_ / "damaged_gnss.txt";
  {
    std::ifstream in(gnss());
    std::ofstream o(damaged);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (n == 10)
        o << "2022-05-30 20:14:06.000000;-68.51467;GARBAGE;20.900;2;1\n";  // replaces line 10
      else
        o << line << "\n";
    }
  }
  const auto out = dir_ / "d.auv";
  auto r =
      run_command(tool() + " --json " + shell_quote(damaged.string()) + " -o " + shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 4) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["skipped"], 1);
  EXPECT_NE(j["issues"][0]["what"].get<std::string>().find("nav.hydroblock: line 10: bad latitude"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(j["per_input"][0]["records"], 299);
  EXPECT_EQ(read_back(out).topics.at("/nav/fix"), 299u);
}

TEST_F(SonarDecodeCli, UnrecognisedInputExitsThreeNamingTheFileAndTheFormatsTried) {
  const auto junk = dir_ / "junk.bin";
  {
    std::ofstream o(junk, std::ios::binary);
    for (int i = 0; i < 4096; ++i) o.put(static_cast<char>((i * 131) & 0xff));
  }
  const auto out = dir_ / "never.auv";
  auto r = run_command(tool() + " " + shell_quote(gnss()) + " " + shell_quote(junk.string()) + " -o " +
                       shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("junk.bin"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nav.hydroblock, nav.dvl-a50, nav.nmea, xtf, "), std::string::npos) << r.err;
  // The sonar decoders of issue 4 are listed between xtf and the generic nav.csv, which comes last.
  EXPECT_NE(r.err.find("kongsberg.all, "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(", nav.csv)"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  auto empty = run_command("printf '' | " + tool() + " > /dev/null");
  EXPECT_EQ(empty.exit_code, 3) << empty.err;
  EXPECT_NE(empty.err.find("empty input"), std::string::npos) << empty.err;
}

TEST_F(SonarDecodeCli, AnAuvGivenAsInputIsBadInputThatPointsToAuvlog) {
  const auto out = dir_ / "a.auv";
  ASSERT_EQ(run_command(tool() + " -q " + shell_quote(gnss()) + " -o " + shell_quote(out.string())).exit_code,
            0);
  auto r =
      run_command(tool() + " " + shell_quote(out.string()) + " -o " + shell_quote((dir_ / "b.auv").string()));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("already an .auv (MCAP) file"), std::string::npos) << r.err;
}

TEST_F(SonarDecodeCli, ForcedFormatDecodesWhatTheProbeWouldNotPick) {
  // The Hydroblock GNSS file read as generic CSV: the same 300 fixes.
  const auto out = dir_ / "csv.auv";
  auto r =
      run_command(tool() + " --format nav.csv " + shell_quote(gnss()) + " -o " + shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_back(out).topics.at("/nav/fix"), 300u);
  auto bad =
      run_command(tool() + " --format no.such " + shell_quote(gnss()) + " -o " + shell_quote(out.string()));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("must be one of: nav.hydroblock"), std::string::npos) << bad.err;
}

TEST_F(SonarDecodeCli, ListHelpAndBadOptions) {
  auto list = run_command(tool() + " --list --json");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const auto j = nlohmann::json::parse(list.out);
  ASSERT_EQ(j.size(), decode::registry().decoders().size());  // every registered decoder
  EXPECT_EQ(j[0]["id"], "nav.hydroblock");
  auto text = run_command(tool() + " --list");
  EXPECT_NE(text.out.find("nav.csv"), std::string::npos);
  auto help = run_command(tool() + " --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("Examples:"), std::string::npos);
  EXPECT_NE(help.out.find("--set nav.csv.time_column="), std::string::npos);
  auto unknown = run_command(tool() + " --set nav.csv.no_such_key=1 " + shell_quote(gnss()) + " > /dev/null");
  EXPECT_EQ(unknown.exit_code, 2);
  auto origin = run_command(tool() + " --origin 95,0 " + shell_quote(gnss()) + " > /dev/null");
  EXPECT_EQ(origin.exit_code, 2);
  EXPECT_NE(origin.err.find("origin = 95,0"), std::string::npos) << origin.err;
}

}  // namespace
}  // namespace auvkit::decode
