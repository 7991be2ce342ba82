#include "sim/world.h"

#include <gtest/gtest.h>

#include <numbers>

namespace auvkit::sim {
namespace {

TEST(Seabed, BilinearBetweenNodesAndEdgeValueOutside) {
  Seabed s;
  s.origin_north_m = 10;
  s.origin_east_m = 20;
  s.cell_m = 2;
  s.rows = 2;     // east
  s.columns = 3;  // north
  s.depth_m = {10, 12, 14,   // row 0 (east 20): north 10, 12, 14
               20, 22, 24};  // row 1 (east 22)
  s.backscatter.assign(6, 0.25f);
  EXPECT_DOUBLE_EQ(s.depth_at(10, 20), 10);
  EXPECT_DOUBLE_EQ(s.depth_at(13, 20), 13);
  EXPECT_DOUBLE_EQ(s.depth_at(10, 21), 15);
  EXPECT_DOUBLE_EQ(s.depth_at(12, 21), 17);
  EXPECT_DOUBLE_EQ(s.depth_at(0, 0), 10);      // clamped to node (0, 0)
  EXPECT_DOUBLE_EQ(s.depth_at(100, 100), 24);  // clamped to the far corner
  EXPECT_DOUBLE_EQ(s.backscatter_at(11, 21), 0.25);
  EXPECT_EQ(s.min_depth_m(), 10);
  EXPECT_EQ(s.max_depth_m(), 24);
}

TEST(WorldObject, MovesWithItsVelocityAndReportsItsHorizontalRadius) {
  WorldObject o;
  o.position_m = {1, 2, 30};
  o.velocity_mps = {0.5, 0, 0};
  o.mesh.vertices_m = {{2, 0, 0}, {-2, 0, 0}, {0, 0.5, 3}};
  o.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(o.moving());
  EXPECT_TRUE(o.position_at(10).isApprox(Eigen::Vector3d(6, 2, 30)));
  EXPECT_NEAR(o.horizontal_radius_m(), 2.0, 1e-12);  // the vertical offset of the third vertex does not count
  EXPECT_EQ(to_string(ObjectShape::kCylinder), "cylinder");
}

}  // namespace
}  // namespace auvkit::sim
