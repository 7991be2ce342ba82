// TUM and KITTI trajectory files: write + read round trips on poses known by construction, the stamp
// text, and errors naming the line.
#include "posegraph/trajectory_io.h"

#include <gtest/gtest.h>

#include <sstream>

#include "core/error.h"
#include "geo/rotation.h"
#include "testing/testing.h"

namespace auvkit::posegraph {
namespace {

PoseGraph three_poses() {
  PoseGraph g(Dimension::k3);
  g.add_pose({4, geo::Pose3{geo::from_roll_pitch_yaw(0.1, -0.2, 2.5), {10.5, -3.25, 40.0}}, false,
              std::uint64_t{1700000000123456789}});
  g.add_pose({5, geo::Pose3{geo::from_roll_pitch_yaw(-3.0, 1.2, -0.7), {1e-7, 2e5, -1.0}}, false,
              std::uint64_t{1700000001000000001}});
  g.add_pose({6, geo::Pose3::identity(), false, std::nullopt});
  return g;
}

TEST(TrajectoryIo, TumRoundTripKeepsPosesAndStamps) {
  const PoseGraph g = three_poses();
  std::stringstream s;
  write_tum(g, s);
  // The stamp is printed from the integer nanoseconds, so all 9 decimals are exact.
  EXPECT_EQ(s.str().substr(0, 21), "1700000000.123456789 ");
  const auto back = read_tum(s, "t.tum");
  ASSERT_EQ(back.size(), 3u);
  EXPECT_DOUBLE_EQ(back[0].first, 1700000000.123456789);
  EXPECT_DOUBLE_EQ(back[1].first, 1700000001.000000001);
  EXPECT_EQ(back[2].first, 6.0);  // no stamp: the vertex id
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_TRUE(geo::is_approx(back[i].second, g.poses()[i].T_world_body, 1e-12, 1e-12)) << i;
}

TEST(TrajectoryIo, KittiRoundTripAndLayout) {
  const PoseGraph g = three_poses();
  testing::TempDir dir;
  write_kitti(g, dir / "k.txt");
  const auto back = read_kitti(dir / "k.txt");
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].first, static_cast<double>(i));
    EXPECT_TRUE(geo::is_approx(back[i].second, g.poses()[i].T_world_body, 1e-12, 1e-12)) << i;
  }
  // The identity pose is "1 0 0 0 0 1 0 0 0 0 1 0": R row-major with t in columns 4, 8, 12.
  std::stringstream s;
  write_kitti(std::vector<StampedPose>{{0.0, geo::Pose3{Eigen::Quaterniond::Identity(), {7, 8, 9}}}}, s);
  EXPECT_EQ(s.str(), "1 0 0 7 0 1 0 8 0 0 1 9\n");
}

TEST(TrajectoryIo, StampedPosesTumRoundTrip) {
  const std::vector<StampedPose> poses{{0.5, geo::Pose3{geo::from_roll_pitch_yaw(0.3, 0.2, 0.1), {1, 2, 3}}}};
  testing::TempDir dir;
  write_tum(poses, dir / "p.tum");
  const auto back = read_tum(dir / "p.tum");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].first, 0.5);
  EXPECT_TRUE(geo::is_approx(back[0].second, poses[0].second, 1e-15, 1e-15));
}

std::string error_of(const std::string& text, bool kitti) {
  std::istringstream in(text);
  try {
    kitti ? read_kitti(in, "traj.txt") : read_tum(in, "traj.txt");
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TrajectoryIo, MalformedLinesNameTheLine) {
  EXPECT_NE(
      error_of("# header\n0 1 2 3 0 0 0 1\n1 2 3\n", false).find("traj.txt: at byte 25: line 3: expected 8"),
      std::string::npos)
      << error_of("# header\n0 1 2 3 0 0 0 1\n1 2 3\n", false);
  EXPECT_NE(error_of("0 1 2 nan 0 0 0 1\n", false).find("line 1: field 4"), std::string::npos);
  EXPECT_NE(error_of("0 1 2 3 0 0 0 0\n", false).find("line 1: the quaternion"), std::string::npos);
  EXPECT_NE(error_of("\n2 0 0 0 0 1 0 0 0 0 1 0\n", true).find("line 2: the 3x3 block is not a rotation"),
            std::string::npos);
  EXPECT_NE(error_of("1 0 0 0 0 1 0 0 0 0 1 x\n", true).find("line 1: field 12 ('x') is not a number"),
            std::string::npos);
}

}  // namespace
}  // namespace auvkit::posegraph
