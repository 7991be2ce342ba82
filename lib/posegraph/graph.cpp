#include "posegraph/graph.h"

namespace auvkit::posegraph {

PoseVertex& PoseGraph::add_pose(const PoseVertex& vertex) {
  if (auto it = pose_slots_.find(vertex.id); it != pose_slots_.end()) {
    poses_[it->second] = vertex;
    return poses_[it->second];
  }
  pose_slots_.emplace(vertex.id, poses_.size());
  return poses_.emplace_back(vertex);
}

LandmarkVertex& PoseGraph::add_landmark(const LandmarkVertex& vertex) {
  if (auto it = landmark_slots_.find(vertex.id); it != landmark_slots_.end()) {
    landmarks_[it->second] = vertex;
    return landmarks_[it->second];
  }
  landmark_slots_.emplace(vertex.id, landmarks_.size());
  return landmarks_.emplace_back(vertex);
}

std::optional<std::size_t> PoseGraph::pose_slot(Key id) const {
  const auto it = pose_slots_.find(id);
  if (it == pose_slots_.end()) return std::nullopt;
  return it->second;
}

std::optional<std::size_t> PoseGraph::landmark_slot(Key id) const {
  const auto it = landmark_slots_.find(id);
  if (it == landmark_slots_.end()) return std::nullopt;
  return it->second;
}

const PoseVertex* PoseGraph::find_pose(Key id) const {
  const auto slot = pose_slot(id);
  return slot ? &poses_[*slot] : nullptr;
}
PoseVertex* PoseGraph::find_pose(Key id) {
  const auto slot = pose_slot(id);
  return slot ? &poses_[*slot] : nullptr;
}
const LandmarkVertex* PoseGraph::find_landmark(Key id) const {
  const auto slot = landmark_slot(id);
  return slot ? &landmarks_[*slot] : nullptr;
}
LandmarkVertex* PoseGraph::find_landmark(Key id) {
  const auto slot = landmark_slot(id);
  return slot ? &landmarks_[*slot] : nullptr;
}

}  // namespace auvkit::posegraph
