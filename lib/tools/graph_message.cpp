#include "tools/graph_message.h"

#include <set>

namespace auvkit::tools {
namespace {

void set_pose(foxglove::Pose* out, const geo::Pose3& T) {
  out->mutable_position()->set_x(T.p_m.x());
  out->mutable_position()->set_y(T.p_m.y());
  out->mutable_position()->set_z(T.p_m.z());
  out->mutable_orientation()->set_x(T.q.x());
  out->mutable_orientation()->set_y(T.q.y());
  out->mutable_orientation()->set_z(T.q.z());
  out->mutable_orientation()->set_w(T.q.w());
}

void add_matrix(google::protobuf::RepeatedField<double>* out, const Eigen::MatrixXd& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) out->Add(m(r, c));
}

void add_pose3(google::protobuf::RepeatedField<double>* out, const geo::Pose3& T) {
  for (double v : {T.p_m.x(), T.p_m.y(), T.p_m.z(), T.q.x(), T.q.y(), T.q.z(), T.q.w()}) out->Add(v);
}

GraphFactor& add_factor(auvkit::PoseGraph& msg, GraphFactor::Type type,
                        std::initializer_list<posegraph::Key> nodes, const char* source) {
  GraphFactor& f = *msg.add_factors();
  f.set_id(static_cast<uint64_t>(msg.factors_size() - 1));
  f.set_type(type);
  for (posegraph::Key k : nodes) f.add_node_ids(static_cast<uint64_t>(k));
  f.set_source(source);
  return f;
}

}  // namespace

auvkit::PoseGraph to_graph_message(const posegraph::PoseGraph& graph, const slam::SolveReport& report,
                                   uint64_t stamp_ns) {
  auvkit::PoseGraph msg;
  msg.set_stamp_ns(stamp_ns);
  msg.set_frame_id("world");
  msg.set_sensor("slam-batch");
  msg.set_initial_cost(report.initial_cost);
  msg.set_final_cost(report.final_cost);
  msg.set_iterations(static_cast<uint32_t>(std::max(0, report.iterations)));
  msg.set_status(report.converged ? "converged" : "approximate");
  const bool planar = graph.planar();
  for (std::size_t i = 0; i < graph.poses().size(); ++i) {
    const auto& v = graph.poses()[i];
    GraphNode& n = *msg.add_nodes();
    n.set_id(static_cast<uint64_t>(v.id));
    n.set_kind(planar ? GraphNode::KIND_POSE2 : GraphNode::KIND_POSE3);
    n.set_stamp_ns(v.stamp_ns.value_or(0));
    set_pose(n.mutable_pose(), v.T_world_body);
    n.set_fixed(v.fixed);
    if (i < report.pose_covariances.size())
      add_matrix(n.mutable_covariance(), report.pose_covariances[i].covariance);
  }
  for (std::size_t i = 0; i < graph.landmarks().size(); ++i) {
    const auto& l = graph.landmarks()[i];
    GraphNode& n = *msg.add_nodes();
    n.set_id(static_cast<uint64_t>(l.id));
    n.set_kind(GraphNode::KIND_POINT3);
    geo::Pose3 T;
    T.p_m = l.p_world_m;
    set_pose(n.mutable_pose(), T);
    if (i < report.landmark_covariances.size())
      add_matrix(n.mutable_covariance(), report.landmark_covariances[i].covariance);
  }
  const std::set<std::size_t> rejected(report.rejected_loop_closures.begin(),
                                       report.rejected_loop_closures.end());
  for (std::size_t i = 0; i < graph.edges.size(); ++i) {
    const auto& e = graph.edges[i];
    const bool odometry = e.kind == posegraph::EdgeKind::kOdometry;
    GraphFactor& f =
        add_factor(msg, planar ? GraphFactor::TYPE_RELATIVE_POSE2 : GraphFactor::TYPE_RELATIVE_POSE3,
                   {e.from, e.to}, odometry ? "odometry" : "loop_closure");
    if (planar) {
      for (double v : {e.T_from_to.p_m.x(), e.T_from_to.p_m.y(), posegraph::yaw_of(e.T_from_to.q)})
        f.add_measurement(v);
    } else {
      add_pose3(f.mutable_measurement(), e.T_from_to);
    }
    add_matrix(f.mutable_information(), e.information);
    f.set_outlier(rejected.count(i) > 0);
  }
  for (const auto& p : graph.priors) {
    GraphFactor& f = add_factor(msg, planar ? GraphFactor::TYPE_PRIOR_POSE2 : GraphFactor::TYPE_PRIOR_POSE3,
                                {p.id}, "prior");
    if (planar) {
      for (double v : {p.T_world_body.p_m.x(), p.T_world_body.p_m.y(), posegraph::yaw_of(p.T_world_body.q)})
        f.add_measurement(v);
    } else {
      add_pose3(f.mutable_measurement(), p.T_world_body);
    }
    add_matrix(f.mutable_information(), p.information);
  }
  for (const auto& d : graph.depths) {
    GraphFactor& f = add_factor(msg, GraphFactor::TYPE_ABSOLUTE_DEPTH, {d.id}, "depth");
    f.add_measurement(d.depth_m);
    f.add_information(1.0 / (d.sigma_m * d.sigma_m));
  }
  for (const auto& r : graph.roll_pitch) {
    GraphFactor& f = add_factor(msg, GraphFactor::TYPE_ABSOLUTE_ROLL_PITCH, {r.id}, "attitude");
    f.add_measurement(r.roll_rad);
    f.add_measurement(r.pitch_rad);
    add_matrix(f.mutable_information(), r.information);
  }
  for (const auto& p : graph.positions) {
    GraphFactor& f = add_factor(msg, GraphFactor::TYPE_ABSOLUTE_POSITION, {p.id}, "fix");
    for (int k = 0; k < 3; ++k) f.add_measurement(p.p_world_m[k]);
    Eigen::Matrix3d info = p.information;
    if (p.horizontal_only) info.row(2).setZero(), info.col(2).setZero();  // z carries nothing
    add_matrix(f.mutable_information(), info);
  }
  for (const auto& c : graph.planar_constraints) {
    GraphFactor& f = add_factor(msg, GraphFactor::TYPE_PLANAR_SONAR, {c.from, c.to}, "sonar");
    for (double v : {c.dx_m, c.dy_m, c.dyaw_rad}) f.add_measurement(v);
    add_matrix(f.mutable_information(), c.information);
  }
  for (const auto& c : graph.camera_constraints) {
    GraphFactor& f = add_factor(msg, GraphFactor::TYPE_CAMERA_5DOF, {c.from, c.to}, "camera");
    for (double v :
         {c.azimuth_rad, c.elevation_rad, c.q_from_to.x(), c.q_from_to.y(), c.q_from_to.z(), c.q_from_to.w()})
      f.add_measurement(v);
    add_matrix(f.mutable_information(), c.information);
  }
  for (const auto& o : graph.observations) {
    GraphFactor& f = add_factor(msg, GraphFactor::TYPE_LANDMARK_POSITION, {o.pose, o.landmark}, "detection");
    for (int k = 0; k < 3; ++k) f.add_measurement(o.p_body_m[k]);
    add_matrix(f.mutable_information(), o.information);
  }
  return msg;
}

}  // namespace auvkit::tools
