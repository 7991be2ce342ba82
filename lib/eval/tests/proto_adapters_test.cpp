#include "eval/proto_adapters.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "eval/mesh.h"

namespace auvkit::eval {
namespace {

void set(foxglove::Vector3* v, double x, double y, double z) {
  v->set_x(x);
  v->set_y(y);
  v->set_z(z);
}

TEST(ProtoAdapters, ReadsATrajectoryWithAnUnsetQuaternionAsIdentity) {
  ::auvkit::Trajectory msg;
  auto* p = msg.add_poses();
  p->set_stamp_ns(5);
  set(p->mutable_pose()->mutable_position(), 1, 2, 3);
  auto* q = msg.add_poses();
  q->set_stamp_ns(6);
  // 90 degrees about z, not normalised: (w, z) = (2, 2).
  q->mutable_pose()->mutable_orientation()->set_w(2);
  q->mutable_pose()->mutable_orientation()->set_z(2);
  const Trajectory t = trajectory_from(msg);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].stamp_ns, 5u);
  EXPECT_EQ(t[0].T_world_body.p_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(t[0].T_world_body.q.isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_NEAR((t[1].T_world_body.q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
}

TEST(ProtoAdapters, KeepsDetectionsWithAWorldPositionAndConfirmedTracks) {
  ::auvkit::Detections d;
  auto* a = d.add_detections();
  a->set_id(1);
  a->set_class_name("mine_like");
  a->set_score(0.7);
  set(a->mutable_position_m(), 10, 20, 30);
  d.add_detections()->set_id(2);  // no world position: left out
  const std::vector<ObjectPoint> o = objects_from(d);
  ASSERT_EQ(o.size(), 1u);
  EXPECT_EQ(o[0].id, 1u);
  EXPECT_EQ(o[0].class_name, "mine_like");
  EXPECT_DOUBLE_EQ(o[0].score, 0.7);

  ::auvkit::Tracks t;
  t.add_tracks()->set_status(::auvkit::Track::STATUS_CONFIRMED);
  t.add_tracks()->set_status(::auvkit::Track::STATUS_TENTATIVE);
  t.add_tracks()->set_status(::auvkit::Track::STATUS_DELETED);
  EXPECT_EQ(objects_from(t).size(), 1u);
  EXPECT_EQ(objects_from(t, true).size(), 2u);
}

TEST(ProtoAdapters, ReadsAnInlineMeshAndRefusesBrokenOnes) {
  ::auvkit::Mesh m;
  m.set_name("box");
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) m.add_positions_m(v);
  for (uint32_t i : {0u, 1u, 2u}) m.add_triangles(i);
  const TriangleMesh mesh = mesh_from(m);
  EXPECT_EQ(mesh.vertices_m.size(), 3u);
  EXPECT_DOUBLE_EQ(mesh.area_m2(), 0.5);
  m.add_triangles(7);
  EXPECT_THROW(mesh_from(m), core::InputError);  // 4 indices
  m.add_triangles(0);
  m.add_triangles(1);
  EXPECT_THROW(mesh_from(m), core::InputError);  // vertex 7 of 3
  ::auvkit::Mesh attached;
  attached.set_attachment("hull.ply");
  EXPECT_THROW(mesh_from(attached), core::InputError);
}

TEST(ProtoAdapters, UnpacksGridFieldsWithNoData) {
  // 2 rows x 3 columns, cells of (float32 depth, float64 sigma) = 12 bytes, rows padded to 40 bytes.
  foxglove::Grid g;
  g.set_column_count(3);
  g.set_cell_stride(12);
  g.set_row_stride(40);
  g.mutable_cell_size()->set_x(0.5);
  g.mutable_cell_size()->set_y(0.25);
  set(g.mutable_pose()->mutable_position(), 100, 200, 0);
  auto* fd = g.add_fields();
  fd->set_name("depth_m");
  fd->set_offset(0);
  fd->set_type(foxglove::PackedElementField::FLOAT32);
  auto* fs = g.add_fields();
  fs->set_name("uncertainty_m");
  fs->set_offset(4);
  fs->set_type(foxglove::PackedElementField::FLOAT64);
  std::string data(80, '\0');
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) {
      const float depth = (r == 1 && c == 2) ? -9999.f : 10.f * r + c;
      const double sigma = 0.1 * (c + 1);
      std::memcpy(&data[r * 40 + c * 12], &depth, 4);
      std::memcpy(&data[r * 40 + c * 12 + 4], &sigma, 8);
    }
  }
  g.set_data(data);
  GridFields f;
  f.nodata = -9999.0;
  const DepthGrid d = depth_grid_from(g, f);
  EXPECT_EQ(d.rows, 2u);
  EXPECT_EQ(d.columns, 3u);
  EXPECT_DOUBLE_EQ(d.cell_size_x_m, 0.5);
  EXPECT_DOUBLE_EQ(d.origin_y_m, 200.0);
  EXPECT_DOUBLE_EQ(d.depth_m[d.index(1, 1)], 11.0);
  EXPECT_TRUE(std::isnan(d.depth_m[d.index(1, 2)]));
  EXPECT_DOUBLE_EQ(d.sigma_m[d.index(0, 2)], 0.3);
  f.depth = "elevation";
  EXPECT_THROW(depth_grid_from(g, f), core::InputError);
  g.set_row_stride(20);  // one row of 20 bytes, but its third cell's depth ends at byte 2 * 12 + 4 = 28
  g.set_data(std::string(20, '\0'));
  EXPECT_THROW(depth_grid_from(g, {}), core::InputError);
}

TEST(ProtoAdapters, ViewpointsComeFromWaypointsAndNavStates) {
  ::auvkit::CoveragePlan plan;
  for (int i = 0; i < 3; ++i) {
    auto* w = plan.add_waypoints();
    w->mutable_position_m()->set_x(10.0 * i);
    w->mutable_position_m()->set_z(5.0);
    w->set_yaw_rad(0.1 * i);
    w->set_pitch_rad(-0.2);
  }
  const auto v = viewpoints_from(plan);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_DOUBLE_EQ(v[2].position_m.x(), 20.0);
  EXPECT_DOUBLE_EQ(v[2].position_m.z(), 5.0);
  EXPECT_DOUBLE_EQ(v[2].yaw_rad, 0.2);
  EXPECT_DOUBLE_EQ(v[1].pitch_rad, -0.2);
  EXPECT_DOUBLE_EQ(v[1].roll_rad, 0.0);
  // A NavState's orientation: yaw 90 deg, pitch -30 deg, roll 10 deg (ZYX) come back as such.
  ::auvkit::NavState nav;
  nav.mutable_position_m()->set_y(3.0);
  const Eigen::Quaterniond q = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-M_PI / 6, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(M_PI / 18, Eigen::Vector3d::UnitX());
  nav.mutable_orientation()->set_w(q.w());
  nav.mutable_orientation()->set_x(q.x());
  nav.mutable_orientation()->set_y(q.y());
  nav.mutable_orientation()->set_z(q.z());
  const Viewpoint p = viewpoint_from(nav);
  EXPECT_DOUBLE_EQ(p.position_m.y(), 3.0);
  EXPECT_NEAR(p.yaw_rad, M_PI / 2, 1e-12);
  EXPECT_NEAR(p.pitch_rad, -M_PI / 6, 1e-12);
  EXPECT_NEAR(p.roll_rad, M_PI / 18, 1e-12);
  // Unset orientation: level, north.
  EXPECT_DOUBLE_EQ(viewpoint_from(::auvkit::NavState{}).yaw_rad, 0.0);
}

}  // namespace
}  // namespace auvkit::eval
