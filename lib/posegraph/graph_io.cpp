// g2o, TORO and iSAM graph files (docs/slam/graph_files.md has the grammars and conventions).
#include "posegraph/graph_io.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::posegraph {
namespace {

// ---------------------------------------------------------------------------------------------------
// Lines and fields

struct Line {
  std::size_t number = 0;                // 1-based
  std::uint64_t offset = 0;              // byte offset of the line's first character
  std::vector<std::string_view> fields;  // fields[0] is the tag
};

// Splits a text stream into lines of whitespace-separated fields; blank lines and '#' comments (to the
// end of the line) are not returned but are counted.
class LineSource {
 public:
  explicit LineSource(std::istream& in) : in_(in) {}

  bool next(Line& line) {
    while (std::getline(in_, text_)) {
      const std::uint64_t start = offset_;
      offset_ += text_.size() + 1;
      ++number_;
      if (const auto hash = text_.find('#'); hash != std::string::npos) text_.resize(hash);
      line.fields.clear();
      std::size_t i = 0;
      while (i < text_.size()) {
        while (i < text_.size() && std::isspace(static_cast<unsigned char>(text_[i]))) ++i;
        const std::size_t begin = i;
        while (i < text_.size() && !std::isspace(static_cast<unsigned char>(text_[i]))) ++i;
        if (i > begin) line.fields.emplace_back(text_.data() + begin, i - begin);
      }
      if (line.fields.empty()) continue;
      line.number = number_;
      line.offset = start;
      return true;
    }
    return false;
  }
  std::size_t lines_read() const { return number_; }

 private:
  std::istream& in_;
  std::string text_;
  std::uint64_t offset_ = 0;
  std::size_t number_ = 0;
};

[[noreturn]] void fail(const std::string& file, const Line& line, const std::string& what) {
  throw core::InputError(file, line.offset, "line " + std::to_string(line.number) + ": " + what);
}

std::string tag_of(const Line& line) { return std::string(line.fields[0]); }

// The tag has exactly `count` fields after it (or one of two counts).
void expect_fields(const std::string& file, const Line& line, std::size_t count,
                   std::size_t alternative = 0) {
  const std::size_t have = line.fields.size() - 1;
  if (have == count || (alternative != 0 && have == alternative)) return;
  std::string want = std::to_string(count);
  if (alternative != 0) want += " or " + std::to_string(alternative);
  fail(file, line, tag_of(line) + " needs " + want + " numbers after the tag, found " + std::to_string(have));
}

std::optional<double> parse_double(std::string_view s) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);  // from_chars does not take a leading '+'
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty()) return std::nullopt;
  return value;
}

double number(const std::string& file, const Line& line, std::size_t index) {
  const auto value = parse_double(line.fields[index]);
  if (!value)
    fail(file, line,
         "field " + std::to_string(index) + " of " + tag_of(line) + " ('" + std::string(line.fields[index]) +
             "') is not a number");
  if (!std::isfinite(*value))
    fail(file, line,
         "field " + std::to_string(index) + " of " + tag_of(line) + " ('" + std::string(line.fields[index]) +
             "') is not finite");
  return *value;
}

Key key(const std::string& file, const Line& line, std::size_t index) {
  std::string_view s = line.fields[index];
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  Key value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty())
    fail(file, line,
         "field " + std::to_string(index) + " of " + tag_of(line) + " ('" + std::string(line.fields[index]) +
             "') is not an integer id");
  return value;
}

// n(n+1)/2 numbers from `first`, upper triangle row by row (UT-RM), as a matrix with the lower triangle
// zero (for square-root information) or mirrored (for information).
Eigen::MatrixXd upper_triangle(const std::string& file, const Line& line, std::size_t first, int n,
                               bool symmetric) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  std::size_t k = first;
  for (int r = 0; r < n; ++r)
    for (int c = r; c < n; ++c) {
      M(r, c) = number(file, line, k++);
      if (symmetric) M(c, r) = M(r, c);
    }
  return M;
}

// Information from an upper-triangular square-root information R: Omega = R^T R (not the entries
// squared one by one).
Eigen::MatrixXd information_from_sqrt(const Eigen::MatrixXd& R) { return R.transpose() * R; }

Eigen::Quaterniond unit_quaternion(const std::string& file, const Line& line, std::size_t first) {
  // File order qx qy qz qw (w last, as Eigen's coeffs()).
  Eigen::Quaterniond q(number(file, line, first + 3), number(file, line, first),
                       number(file, line, first + 1), number(file, line, first + 2));
  const double norm = q.norm();
  if (!(norm > 1e-12) || !std::isfinite(norm))
    fail(file, line,
         tag_of(line) + " has a quaternion of norm " + std::to_string(norm) + ", which is not a rotation");
  q.coeffs() /= norm;
  return q;
}

// ---------------------------------------------------------------------------------------------------
// Graph building shared by the readers

// Consecutive ids are odometry in either direction (gtsam/w100.graph states some as "EDGE2 1 0").
EdgeKind kind_for(Key from, Key to) {
  return (to == from + 1 || from == to + 1) ? EdgeKind::kOdometry : EdgeKind::kLoopClosure;
}

const char* dimension_name(Dimension d) { return d == Dimension::k2 ? "2-D" : "3-D"; }

class Builder {
 public:
  Builder(std::string file, GraphFormat format, const ReadOptions& options)
      : file_(std::move(file)), options_(options) {
    if (const auto problem = options_.check()) throw core::UsageError("read_graph: " + *problem);
    report_.format = format;
  }

  const std::string& file() const { return file_; }
  PoseGraph& graph() { return graph_; }
  GraphReadReport& report() { return report_; }

  // Every record states its dimension; the first one fixes the file's.
  void dimension(Dimension d, const Line& line) {
    if (!dimension_) {
      dimension_ = d;
      dimension_line_ = line.number;
      dimension_tag_ = tag_of(line);
      graph_.set_dimension(d);
      return;
    }
    if (*dimension_ != d)
      fail(file_, line,
           tag_of(line) + " is a " + dimension_name(d) + " record but line " +
               std::to_string(dimension_line_) + " (" + dimension_tag_ + ") made the file " +
               dimension_name(*dimension_) + "; mixed 2-D and 3-D files are not supported");
  }

  void unknown_tag(const Line& line) {
    if (!options_.skip_unknown_tags)
      fail(file_, line, "unknown tag '" + tag_of(line) + "' (ReadOptions::skip_unknown_tags is false)");
    ++report_.skipped_tags[tag_of(line)];
  }

  void add_pose_vertex(const Line& line, Key id, const geo::Pose3& T) {
    if (graph_.find_landmark(id)) fail(file_, line, "id " + std::to_string(id) + " is already a landmark");
    PoseVertex v;
    v.id = id;
    v.T_world_body = T;
    graph_.add_pose(v);
    stated_poses_ = true;
    ++report_.records;
  }
  void add_landmark_vertex(const Line& line, Key id, const Eigen::Vector3d& p) {
    if (graph_.find_pose(id)) fail(file_, line, "id " + std::to_string(id) + " is already a pose");
    graph_.add_landmark(LandmarkVertex{id, p});
    stated_landmarks_ = true;
    ++report_.records;
  }
  void add_edge(const Line& line, Key from, Key to, const geo::Pose3& T_from_to, Eigen::MatrixXd information,
                std::optional<EdgeKind> kind = std::nullopt) {
    RelativePoseEdge e;
    e.from = from;
    e.to = to;
    e.T_from_to = T_from_to;
    e.information = std::move(information);
    e.kind = kind ? *kind : kind_for(from, to);
    e.source = SourceRef{file_, line.number};
    graph_.edges.push_back(std::move(e));
    ++report_.records;
  }
  void add_observation(const Line& line, Key pose, Key landmark, const Eigen::Vector3d& p_body_m,
                       const Eigen::Matrix3d& information) {
    LandmarkObservation o;
    o.pose = pose;
    o.landmark = landmark;
    o.p_body_m = p_body_m;
    o.information = information;
    o.source = SourceRef{file_, line.number};
    graph_.observations.push_back(o);
    ++report_.records;
  }

  // After the last line: check every reference, compose an initial guess where the file has none.
  PoseGraph finish(std::size_t lines, GraphReadReport* report) {
    report_.lines = lines;
    if (!dimension_) graph_.set_dimension(Dimension::k3);  // an empty file: nothing says otherwise
    if (!stated_poses_) {
      compose_initial_guess();
      report_.composed_initial_guess = !graph_.edges.empty();
    }
    for (const auto& e : graph_.edges)
      for (const Key k : {e.from, e.to})
        if (!graph_.find_pose(k) || graph_.find_landmark(k))
          throw core::InputError(
              file_, std::nullopt,
              "line " + std::to_string(e.source.line) + ": the edge " + std::to_string(e.from) + " -> " +
                  std::to_string(e.to) + " names pose " + std::to_string(k) +
                  (graph_.find_landmark(k) ? ", which is a landmark" : ", which the file never states"));
    for (const auto& o : graph_.observations) {
      const PoseVertex* pose = graph_.find_pose(o.pose);
      if (!pose)
        throw core::InputError(file_, std::nullopt,
                               "line " + std::to_string(o.source.line) + ": the observation names pose " +
                                   std::to_string(o.pose) + ", which the file never states" +
                                   (stated_poses_ ? "" : " nor reaches by an edge"));
      if (graph_.find_landmark(o.landmark)) continue;
      if (stated_landmarks_ || graph_.find_pose(o.landmark))
        throw core::InputError(
            file_, std::nullopt,
            "line " + std::to_string(o.source.line) + ": the observation names landmark " +
                std::to_string(o.landmark) +
                (graph_.find_pose(o.landmark) ? ", which is a pose" : ", which the file never states"));
      // No landmark vertices in the file: start the landmark at its first observation.
      graph_.add_landmark(LandmarkVertex{o.landmark, pose->T_world_body * o.p_body_m});
    }
    if (report) *report = report_;
    return std::move(graph_);
  }

 private:
  // Poses the file does not state, composed from the edges. The first edge's `from` pose is the
  // identity; from every pose that becomes known the odometry chain (edges to = from + 1) is followed
  // both ways; then edges in file order that reach a new pose from a known one (loop closures, for poses
  // no odometry reaches), each again followed along the odometry; a part of the graph no edge connects
  // starts at the identity too. A pose reached over T_from_to gets T_from * T_from_to, or
  // T_to * T_from_to^-1 backwards. (iSAM files list some loop closures before the odometry that reaches
  // their pose, so file order alone would not give iSAM's odometry composition.)
  void compose_initial_guess() {
    const auto& edges = graph_.edges;
    std::unordered_map<Key, std::size_t> odometry_from, odometry_to;  // first odometry edge at each end
    for (std::size_t i = 0; i < edges.size(); ++i)
      if (edges[i].to == edges[i].from + 1) {
        odometry_from.try_emplace(edges[i].from, i);
        odometry_to.try_emplace(edges[i].to, i);
      }
    // Adds the unknown end of e; returns its key, or nullopt when e does not reach a new pose.
    auto reach = [&](const RelativePoseEdge& e) -> std::optional<Key> {
      const PoseVertex* from = graph_.find_pose(e.from);
      const PoseVertex* to = graph_.find_pose(e.to);
      if (from && !to) {
        const geo::Pose3 T = from->T_world_body * e.T_from_to;
        graph_.add_pose(PoseVertex{e.to, T, false, std::nullopt});
        return e.to;
      }
      if (to && !from) {
        const geo::Pose3 T = to->T_world_body * e.T_from_to.inverse();
        graph_.add_pose(PoseVertex{e.from, T, false, std::nullopt});
        return e.from;
      }
      return std::nullopt;
    };
    auto follow_odometry = [&](Key start) {
      std::vector<Key> todo{start};
      while (!todo.empty()) {
        const Key k = todo.back();
        todo.pop_back();
        for (const auto* index : {&odometry_from, &odometry_to})
          if (const auto it = index->find(k); it != index->end())
            if (const auto added = reach(edges[it->second])) todo.push_back(*added);
      }
    };
    std::size_t first_open = 0;  // edges before it have both ends known
    while (true) {
      while (first_open < edges.size() && graph_.find_pose(edges[first_open].from) &&
             graph_.find_pose(edges[first_open].to))
        ++first_open;
      if (first_open == edges.size()) return;
      if (!graph_.find_pose(edges[first_open].from) && !graph_.find_pose(edges[first_open].to)) {
        graph_.add_pose(PoseVertex{edges[first_open].from, geo::Pose3::identity(), false, std::nullopt});
        follow_odometry(edges[first_open].from);
      }
      for (bool progress = true; progress;) {
        progress = false;
        for (std::size_t i = first_open; i < edges.size(); ++i)
          if (const auto added = reach(edges[i])) {
            follow_odometry(*added);
            progress = true;
          }
      }
    }
  }

  std::string file_;
  ReadOptions options_;
  GraphReadReport report_;
  PoseGraph graph_;
  std::optional<Dimension> dimension_;
  std::size_t dimension_line_ = 0;
  std::string dimension_tag_;
  bool stated_poses_ = false;
  bool stated_landmarks_ = false;
};

Eigen::Matrix3d embed_planar_point_information(const Eigen::MatrixXd& info2) {
  // 2-D landmark: x, y from the file; z gets information 1 and no correlation, so the 3x3 stays
  // positive definite and a 2-D solver that uses only the top-left 2x2 sees exactly the file's numbers.
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  I.topLeftCorner<2, 2>() = info2;
  I(2, 2) = 1.0;
  return I;
}

// ---------------------------------------------------------------------------------------------------
// g2o

PoseGraph read_g2o_impl(std::istream& in, const std::string& name, const ReadOptions& options,
                        GraphReadReport* report) {
  Builder b(name, GraphFormat::kG2o, options);
  const std::string& file = b.file();
  LineSource src(in);
  Line line;
  std::vector<std::pair<Key, Line>> fixes;  // applied at the end: FIX may precede its vertex
  std::vector<std::string> fix_texts;
  std::unordered_map<Key, geo::Pose3> offsets;  // PARAMS_SE3OFFSET id -> T_body_sensor
  struct PendingOffset {
    std::size_t observation;
    Key param;
    std::size_t line;
    std::uint64_t offset;
  };
  std::vector<PendingOffset> pending_offsets;
  while (src.next(line)) {
    const std::string_view tag = line.fields[0];
    if (tag == "VERTEX_SE2") {
      expect_fields(file, line, 4);
      b.dimension(Dimension::k2, line);
      b.add_pose_vertex(line, key(file, line, 1),
                        planar_pose(number(file, line, 2), number(file, line, 3), number(file, line, 4)));
    } else if (tag == "EDGE_SE2") {
      expect_fields(file, line, 11);
      b.dimension(Dimension::k2, line);
      const geo::Pose3 z = planar_pose(number(file, line, 3), number(file, line, 4), number(file, line, 5));
      b.add_edge(line, key(file, line, 1), key(file, line, 2), z, upper_triangle(file, line, 6, 3, true));
    } else if (tag == "VERTEX_SE3:QUAT") {
      expect_fields(file, line, 8);
      b.dimension(Dimension::k3, line);
      geo::Pose3 T;
      T.p_m = {number(file, line, 2), number(file, line, 3), number(file, line, 4)};
      T.q = unit_quaternion(file, line, 5);
      b.add_pose_vertex(line, key(file, line, 1), T);
    } else if (tag == "EDGE_SE3:QUAT") {
      expect_fields(file, line, 30);
      b.dimension(Dimension::k3, line);
      geo::Pose3 z;
      z.p_m = {number(file, line, 3), number(file, line, 4), number(file, line, 5)};
      z.q = unit_quaternion(file, line, 6);
      b.add_edge(line, key(file, line, 1), key(file, line, 2), z, upper_triangle(file, line, 10, 6, true));
    } else if (tag == "VERTEX_XY") {
      expect_fields(file, line, 3);
      b.dimension(Dimension::k2, line);
      b.add_landmark_vertex(line, key(file, line, 1), {number(file, line, 2), number(file, line, 3), 0.0});
    } else if (tag == "EDGE_SE2_XY") {
      expect_fields(file, line, 7);
      b.dimension(Dimension::k2, line);
      b.add_observation(line, key(file, line, 1), key(file, line, 2),
                        {number(file, line, 3), number(file, line, 4), 0.0},
                        embed_planar_point_information(upper_triangle(file, line, 5, 2, true)));
    } else if (tag == "VERTEX_TRACKXYZ") {
      expect_fields(file, line, 4);
      b.dimension(Dimension::k3, line);
      b.add_landmark_vertex(line, key(file, line, 1),
                            {number(file, line, 2), number(file, line, 3), number(file, line, 4)});
    } else if (tag == "EDGE_SE3_TRACKXYZ") {
      // from to param_id x y z I11 I12 I13 I22 I23 I33; the point is in the frame of the sensor whose
      // offset PARAMS_SE3OFFSET param_id gives.
      expect_fields(file, line, 12);
      b.dimension(Dimension::k3, line);
      const Key param = key(file, line, 3);
      b.add_observation(line, key(file, line, 1), key(file, line, 2),
                        {number(file, line, 4), number(file, line, 5), number(file, line, 6)},
                        upper_triangle(file, line, 7, 3, true));
      pending_offsets.push_back({b.graph().observations.size() - 1, param, line.number, line.offset});
    } else if (tag == "PARAMS_SE3OFFSET") {
      expect_fields(file, line, 8);
      geo::Pose3 T;
      T.p_m = {number(file, line, 2), number(file, line, 3), number(file, line, 4)};
      T.q = unit_quaternion(file, line, 5);
      offsets[key(file, line, 1)] = T;
    } else if (tag == "FIX") {
      if (line.fields.size() < 2) fail(file, line, "FIX needs at least one vertex id");
      for (std::size_t i = 1; i < line.fields.size(); ++i) fixes.emplace_back(key(file, line, i), line);
    } else {
      b.unknown_tag(line);
    }
  }
  PoseGraph& g = b.graph();
  for (const auto& p : pending_offsets) {
    const auto it = offsets.find(p.param);
    if (it == offsets.end())
      throw core::InputError(file, p.offset,
                             "line " + std::to_string(p.line) + ": EDGE_SE3_TRACKXYZ names parameter " +
                                 std::to_string(p.param) + ", which no PARAMS_SE3OFFSET line defines");
    // p_body = T_body_sensor p_sensor; Omega_body = R Omega_sensor R^T.
    auto& o = g.observations[p.observation];
    const Eigen::Matrix3d R = it->second.q.toRotationMatrix();
    o.p_body_m = it->second * o.p_body_m;
    o.information = R * o.information * R.transpose();
  }
  for (const auto& [id, fix_line] : fixes) {
    PoseVertex* v = g.find_pose(id);
    if (!v) fail(file, fix_line, "FIX names pose " + std::to_string(id) + ", which the file never states");
    v->fixed = true;
  }
  return b.finish(src.lines_read(), report);
}

// ---------------------------------------------------------------------------------------------------
// TORO

// TORO's EDGE2 information order: xx xy yy tt xt yt (GTSAM's "inf_ff inf_fs inf_ss inf_rr inf_fr
// inf_sr"), to our (x, y, theta) matrix.
Eigen::Matrix3d toro_information(const std::array<double, 6>& v) {
  Eigen::Matrix3d M;
  M << v[0], v[1], v[4],  //
      v[1], v[2], v[5],   //
      v[4], v[5], v[3];
  return M;
}

PoseGraph read_toro_impl(std::istream& in, const std::string& name, const ReadOptions& options,
                         GraphReadReport* report) {
  Builder b(name, GraphFormat::kToro, options);
  const std::string& file = b.file();
  LineSource src(in);
  Line line;
  while (src.next(line)) {
    const std::string_view tag = line.fields[0];
    if (tag == "VERTEX2") {
      expect_fields(file, line, 4);
      b.dimension(Dimension::k2, line);
      b.add_pose_vertex(line, key(file, line, 1),
                        planar_pose(number(file, line, 2), number(file, line, 3), number(file, line, 4)));
    } else if (tag == "EDGE2") {
      expect_fields(file, line, 11);
      b.dimension(Dimension::k2, line);
      std::array<double, 6> v;
      for (std::size_t i = 0; i < 6; ++i) v[i] = number(file, line, 6 + i);
      b.add_edge(line, key(file, line, 1), key(file, line, 2),
                 planar_pose(number(file, line, 3), number(file, line, 4), number(file, line, 5)),
                 toro_information(v));
    } else if (tag == "EQUIV") {
      expect_fields(file, line, 2);
      b.dimension(Dimension::k2, line);
      b.add_edge(line, key(file, line, 1), key(file, line, 2), geo::Pose3::identity(),
                 kEquivInformation * Eigen::Matrix3d::Identity(), EdgeKind::kLoopClosure);
      ++b.report().equivalences;
    } else if (tag == "VERTEX3" || tag == "EDGE3") {
      fail(file, line, "TORO 3-D records (" + tag_of(line) + ") are not supported; convert the file to g2o");
    } else {
      b.unknown_tag(line);
    }
  }
  return b.finish(src.lines_read(), report);
}

// ---------------------------------------------------------------------------------------------------
// iSAM

struct IsamObservation {
  Key pose;
  Key landmark;  // the file's landmark number, its own id space
  Eigen::Vector3d p_body_m;
  Eigen::Matrix3d information;
  Line line;
};

Key non_negative_key(const std::string& file, const Line& line, std::size_t index) {
  const Key k = key(file, line, index);
  if (k < 0) fail(file, line, "field " + std::to_string(index) + " of " + tag_of(line) + " is a negative id");
  return k;
}

PoseGraph read_isam_impl(std::istream& in, const std::string& name, const ReadOptions& options,
                         GraphReadReport* report) {
  Builder b(name, GraphFormat::kIsam, options);
  const std::string& file = b.file();
  LineSource src(in);
  Line line;
  std::vector<IsamObservation> observations;
  // iSAM stores an edge with i > j inverted with the ids swapped (Loader.cpp); so do we. The
  // sqrt-information is kept as given, as iSAM does (none of the benchmark files has i > j).
  auto add_pose_edge = [&](Key i, Key j, const geo::Pose3& z, Eigen::MatrixXd information) {
    if (i > j)
      b.add_edge(line, j, i, z.inverse(), std::move(information));
    else
      b.add_edge(line, i, j, z, std::move(information));
  };
  while (src.next(line)) {
    const std::string_view tag = line.fields[0];
    if (tag == "ODOMETRY" || tag == "EDGE2") {
      // i j x y t  sxx sxy sxt syy syt stt
      expect_fields(file, line, 11);
      b.dimension(Dimension::k2, line);
      add_pose_edge(non_negative_key(file, line, 1), non_negative_key(file, line, 2),
                    planar_pose(number(file, line, 3), number(file, line, 4), number(file, line, 5)),
                    information_from_sqrt(upper_triangle(file, line, 6, 3, false)));
    } else if (tag == "EDGE3") {
      // i j x y z roll pitch yaw [21 sqrtinf, UT-RM over (x, y, z, roll, pitch, yaw)]; 8 fields: R = I.
      expect_fields(file, line, 8, 29);
      b.dimension(Dimension::k3, line);
      geo::Pose3 z;
      z.p_m = {number(file, line, 3), number(file, line, 4), number(file, line, 5)};
      z.q = geo::from_roll_pitch_yaw(number(file, line, 6), number(file, line, 7), number(file, line, 8));
      // (roll, pitch, yaw) errors of a small rotation are its rotation vector (rx, ry, rz) to first order,
      // so the file's order is our tangent order and R is used as it stands.
      Eigen::MatrixXd information = line.fields.size() == 9
                                        ? Eigen::MatrixXd::Identity(6, 6)
                                        : information_from_sqrt(upper_triangle(file, line, 9, 6, false));
      add_pose_edge(non_negative_key(file, line, 1), non_negative_key(file, line, 2), z,
                    std::move(information));
    } else if (tag == "LANDMARK") {
      // i l x y  sxx sxy syy
      expect_fields(file, line, 7);
      b.dimension(Dimension::k2, line);
      observations.push_back(
          {non_negative_key(file, line, 1), non_negative_key(file, line, 2),
           Eigen::Vector3d(number(file, line, 3), number(file, line, 4), 0.0),
           embed_planar_point_information(information_from_sqrt(upper_triangle(file, line, 5, 2, false))),
           line});
    } else if (tag == "POINT3") {
      // i l x y z  sxx sxy sxz syy syz szz
      expect_fields(file, line, 11);
      b.dimension(Dimension::k3, line);
      observations.push_back(
          {non_negative_key(file, line, 1), non_negative_key(file, line, 2),
           Eigen::Vector3d(number(file, line, 3), number(file, line, 4), number(file, line, 5)),
           information_from_sqrt(upper_triangle(file, line, 6, 3, false)), line});
    } else {
      b.unknown_tag(line);
    }
  }
  // Poses and landmarks are numbered separately in iSAM; landmark l gets key max_pose + 1 + l.
  Key max_pose = -1;
  for (const auto& e : b.graph().edges) max_pose = std::max({max_pose, e.from, e.to});
  for (const auto& o : observations) max_pose = std::max(max_pose, o.pose);
  const Key offset = max_pose + 1;
  b.report().landmark_key_offset = offset;
  for (const auto& o : observations) {
    if (o.landmark > std::numeric_limits<Key>::max() - offset)
      fail(file, o.line, "landmark id " + std::to_string(o.landmark) + " is too large");
    b.add_observation(o.line, o.pose, offset + o.landmark, o.p_body_m, o.information);
  }
  return b.finish(src.lines_read(), report);
}

// ---------------------------------------------------------------------------------------------------
// Writing

// Shortest text that reads back as the same double (std::to_chars round-trip guarantee).
void put(std::ostream& out, double value) {
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out << ' ';
  out.write(buffer, ptr - buffer);
}

void put_upper(std::ostream& out, const Eigen::MatrixXd& M) {
  for (int r = 0; r < M.rows(); ++r)
    for (int c = r; c < M.cols(); ++c) put(out, M(r, c));
}

void require_expressible(const PoseGraph& g, GraphFormat format) {
  std::string what;
  auto count = [&](std::size_t n, const char* name) {
    if (n) what += (what.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  };
  count(g.priors.size(), "pose priors");
  count(g.depths.size(), "depth factors");
  count(g.roll_pitch.size(), "roll-pitch factors");
  count(g.positions.size(), "position factors");
  count(g.planar_constraints.size(), "planar constraints");
  count(g.camera_constraints.size(), "camera constraints");
  if (!what.empty())
    throw core::UsageError("write_graph: " + to_string(format) + " files cannot hold the graph's " + what);
  const int n = tangent_dim(g.dimension());
  for (const auto& e : g.edges)
    if (e.information.rows() != n || e.information.cols() != n)
      throw core::UsageError("write_graph: edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) +
                             " has a " + std::to_string(e.information.rows()) + "x" +
                             std::to_string(e.information.cols()) + " information matrix in a " +
                             dimension_name(g.dimension()) + " graph");
}

void finish_stream(std::ostream& out, GraphFormat format) {
  out.flush();
  if (!out) throw core::OutputError("write_graph: writing the " + to_string(format) + " file failed");
}

bool is_equivalence(const RelativePoseEdge& e) {
  return e.kind == EdgeKind::kLoopClosure && e.information.rows() == 3 && e.information.cols() == 3 &&
         e.T_from_to.p_m.isZero(0.0) && e.T_from_to.q.coeffs() == Eigen::Quaterniond::Identity().coeffs() &&
         e.information == kEquivInformation * Eigen::MatrixXd::Identity(3, 3);
}

// Upper-triangular R with R^T R = Omega (R = U of the Cholesky factorisation, positive diagonal).
Eigen::MatrixXd sqrt_information(const Eigen::MatrixXd& information, const std::string& what) {
  Eigen::LLT<Eigen::MatrixXd> llt(information);
  if (llt.info() != Eigen::Success)
    throw core::UsageError("write_graph: the information matrix of " + what +
                           " is not positive definite, so iSAM's square-root information does not exist");
  return llt.matrixU();
}

}  // namespace

// ---------------------------------------------------------------------------------------------------

std::size_t GraphReadReport::skipped_lines() const {
  std::size_t n = 0;
  for (const auto& [tag, count] : skipped_tags) n += count;
  return n;
}

std::string to_string(GraphFormat format) {
  switch (format) {
    case GraphFormat::kG2o:
      return "g2o";
    case GraphFormat::kToro:
      return "toro";
    case GraphFormat::kIsam:
      return "isam";
  }
  return "?";
}

GraphFormat parse_graph_format(const std::string& text) {
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const GraphFormat f : {GraphFormat::kG2o, GraphFormat::kToro, GraphFormat::kIsam})
    if (lower == to_string(f)) return f;
  throw core::UsageError("graph format '" + text + "' is unknown; the choices are g2o, toro, isam");
}

std::optional<GraphFormat> sniff_graph_format(std::istream& in) {
  LineSource src(in);
  Line line;
  // The first known tag decides, looking at most at the first 1000 lines.
  for (int n = 0; n < 1000 && src.next(line); ++n) {
    const std::string_view tag = line.fields[0];
    if (tag.starts_with("VERTEX_") || tag.starts_with("EDGE_") || tag == "FIX" || tag.starts_with("PARAMS_"))
      return GraphFormat::kG2o;
    if (tag == "VERTEX2" || tag == "VERTEX3" || tag == "EQUIV") return GraphFormat::kToro;
    if (tag == "ODOMETRY" || tag == "LANDMARK" || tag == "EDGE3" || tag == "POINT3")
      return GraphFormat::kIsam;
    if (tag == "EDGE2") {
      // TORO and iSAM share EDGE2 i j x y t + 6 numbers. Read as TORO information (xx xy yy tt xt yt),
      // a real TORO file gives a positive-definite matrix; iSAM's upper-triangular square root
      // (sxx sxy sxt syy syt stt) has sxt = TORO's yy, zero in every diagonal-noise file, so it does not.
      if (line.fields.size() != 12) return GraphFormat::kIsam;
      std::array<double, 6> v{};
      for (std::size_t i = 0; i < 6; ++i) {
        const auto d = parse_double(line.fields[6 + i]);
        if (!d || !std::isfinite(*d)) return GraphFormat::kToro;  // let the TORO reader name the field
        v[i] = *d;
      }
      const Eigen::Matrix3d M = toro_information(v);
      Eigen::LLT<Eigen::Matrix3d> llt(M);
      return llt.info() == Eigen::Success ? GraphFormat::kToro : GraphFormat::kIsam;
    }
  }
  return std::nullopt;
}

GraphFormat graph_format_from_path(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".g2o") return GraphFormat::kG2o;
  if (ext == ".graph" || ext == ".toro") return GraphFormat::kToro;
  std::ifstream in(path);
  if (!in)
    throw core::UsageError("graph file " + path.string() +
                           ": cannot open it to tell its format: " + std::strerror(errno));
  if (const auto f = sniff_graph_format(in)) return *f;
  throw core::UsageError("graph file " + path.string() +
                         ": cannot tell the format (no g2o, TORO or iSAM tag in its first 1000 lines); "
                         "name it .g2o / .graph / .toro or give the format");
}

PoseGraph read_g2o(std::istream& in, const std::string& name, const ReadOptions& options,
                   GraphReadReport* report) {
  return read_g2o_impl(in, name, options, report);
}
PoseGraph read_toro(std::istream& in, const std::string& name, const ReadOptions& options,
                    GraphReadReport* report) {
  return read_toro_impl(in, name, options, report);
}
PoseGraph read_isam(std::istream& in, const std::string& name, const ReadOptions& options,
                    GraphReadReport* report) {
  return read_isam_impl(in, name, options, report);
}

PoseGraph read_graph(std::istream& in, const std::string& name, GraphFormat format,
                     const ReadOptions& options, GraphReadReport* report) {
  switch (format) {
    case GraphFormat::kG2o:
      return read_g2o_impl(in, name, options, report);
    case GraphFormat::kToro:
      return read_toro_impl(in, name, options, report);
    case GraphFormat::kIsam:
      return read_isam_impl(in, name, options, report);
  }
  throw core::UsageError("read_graph: unknown format");
}

PoseGraph read_graph(const std::filesystem::path& path, std::optional<GraphFormat> format,
                     const ReadOptions& options, GraphReadReport* report) {
  const GraphFormat f = format ? *format : graph_format_from_path(path);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw core::InputError(path.string(), std::nullopt, std::string("cannot open: ") + std::strerror(errno));
  return read_graph(in, path.string(), f, options, report);
}

void write_g2o(const PoseGraph& g, std::ostream& out) {
  require_expressible(g, GraphFormat::kG2o);
  if (g.planar()) {
    for (const auto& v : g.poses()) {
      out << "VERTEX_SE2 " << v.id;
      put(out, v.T_world_body.p_m.x());
      put(out, v.T_world_body.p_m.y());
      put(out, yaw_of(v.T_world_body.q));
      out << '\n';
    }
    for (const auto& l : g.landmarks()) {
      out << "VERTEX_XY " << l.id;
      put(out, l.p_world_m.x());
      put(out, l.p_world_m.y());
      out << '\n';
    }
    for (const auto& e : g.edges) {
      out << "EDGE_SE2 " << e.from << ' ' << e.to;
      put(out, e.T_from_to.p_m.x());
      put(out, e.T_from_to.p_m.y());
      put(out, yaw_of(e.T_from_to.q));
      put_upper(out, e.information);
      out << '\n';
    }
    for (const auto& o : g.observations) {
      out << "EDGE_SE2_XY " << o.pose << ' ' << o.landmark;
      put(out, o.p_body_m.x());
      put(out, o.p_body_m.y());
      put_upper(out, o.information.topLeftCorner<2, 2>());
      out << '\n';
    }
  } else {
    auto put_pose = [&](const geo::Pose3& T) {
      for (int i = 0; i < 3; ++i) put(out, T.p_m[i]);
      for (int i = 0; i < 4; ++i) put(out, T.q.coeffs()[i]);  // x y z w
    };
    if (!g.observations.empty()) out << "PARAMS_SE3OFFSET 0 0 0 0 0 0 0 1\n";  // sensor = body
    for (const auto& v : g.poses()) {
      out << "VERTEX_SE3:QUAT " << v.id;
      put_pose(v.T_world_body);
      out << '\n';
    }
    for (const auto& l : g.landmarks()) {
      out << "VERTEX_TRACKXYZ " << l.id;
      for (int i = 0; i < 3; ++i) put(out, l.p_world_m[i]);
      out << '\n';
    }
    for (const auto& e : g.edges) {
      out << "EDGE_SE3:QUAT " << e.from << ' ' << e.to;
      put_pose(e.T_from_to);
      put_upper(out, e.information);
      out << '\n';
    }
    for (const auto& o : g.observations) {
      out << "EDGE_SE3_TRACKXYZ " << o.pose << ' ' << o.landmark << " 0";
      for (int i = 0; i < 3; ++i) put(out, o.p_body_m[i]);
      put_upper(out, o.information);
      out << '\n';
    }
  }
  for (const auto& v : g.poses())
    if (v.fixed) out << "FIX " << v.id << '\n';
  finish_stream(out, GraphFormat::kG2o);
}

void write_toro(const PoseGraph& g, std::ostream& out) {
  require_expressible(g, GraphFormat::kToro);
  if (!g.planar()) throw core::UsageError("write_graph: TORO files are 2-D only; write a 3-D graph as g2o");
  if (!g.observations.empty() || !g.landmarks().empty())
    throw core::UsageError("write_graph: TORO files cannot hold landmarks; write the graph as g2o");
  for (const auto& v : g.poses()) {
    out << "VERTEX2 " << v.id;
    put(out, v.T_world_body.p_m.x());
    put(out, v.T_world_body.p_m.y());
    put(out, yaw_of(v.T_world_body.q));
    out << '\n';
  }
  for (const auto& e : g.edges) {
    if (is_equivalence(e)) {
      out << "EQUIV " << e.from << ' ' << e.to << '\n';
      continue;
    }
    const Eigen::MatrixXd& M = e.information;
    out << "EDGE2 " << e.from << ' ' << e.to;
    put(out, e.T_from_to.p_m.x());
    put(out, e.T_from_to.p_m.y());
    put(out, yaw_of(e.T_from_to.q));
    for (const double v : {M(0, 0), M(0, 1), M(1, 1), M(2, 2), M(0, 2), M(1, 2)}) put(out, v);
    out << '\n';
  }
  finish_stream(out, GraphFormat::kToro);
}

void write_isam(const PoseGraph& g, std::ostream& out) {
  require_expressible(g, GraphFormat::kIsam);
  // iSAM has no vertex records: the reader composes poses from the edges in order, and a landmark starts
  // at its first observation. Landmarks are numbered key - (largest pose key + 1), as read_isam made
  // them, when every landmark key is above the poses; otherwise by their order in the graph.
  Key max_pose = -1;
  for (const auto& v : g.poses()) max_pose = std::max(max_pose, v.id);
  std::unordered_map<Key, Key> landmark_number;
  bool offset_numbering = true;
  for (const auto& l : g.landmarks()) offset_numbering = offset_numbering && l.id > max_pose;
  for (std::size_t i = 0; i < g.landmarks().size(); ++i) {
    const Key id = g.landmarks()[i].id;
    landmark_number[id] = offset_numbering ? id - (max_pose + 1) : static_cast<Key>(i);
  }
  for (const auto& v : g.poses())
    if (v.id < 0)
      throw core::UsageError("write_graph: iSAM files need non-negative ids; pose " + std::to_string(v.id));

  // An observation follows the edge that first reaches its pose, so the file stays in time order.
  std::unordered_map<Key, std::size_t> first_edge;
  for (std::size_t i = 0; i < g.edges.size(); ++i)
    for (const Key k : {g.edges[i].from, g.edges[i].to}) first_edge.try_emplace(k, i);
  std::vector<std::vector<std::size_t>> after_edge(g.edges.size());
  for (std::size_t i = 0; i < g.observations.size(); ++i) {
    const auto& o = g.observations[i];
    const auto it = first_edge.find(o.pose);
    if (it == first_edge.end())
      throw core::UsageError("write_graph: pose " + std::to_string(o.pose) +
                             " has observations but no edge, so an iSAM file cannot state it");
    if (!landmark_number.count(o.landmark))
      throw core::UsageError("write_graph: an observation names landmark " + std::to_string(o.landmark) +
                             ", which the graph does not hold");
    after_edge[it->second].push_back(i);
  }
  const bool planar = g.planar();
  for (std::size_t i = 0; i < g.edges.size(); ++i) {
    const auto& e = g.edges[i];
    const std::string what = "edge " + std::to_string(e.from) + " -> " + std::to_string(e.to);
    const Eigen::MatrixXd R = sqrt_information(e.information, what);
    if (planar) {
      out << "EDGE2 " << e.from << ' ' << e.to;
      put(out, e.T_from_to.p_m.x());
      put(out, e.T_from_to.p_m.y());
      put(out, yaw_of(e.T_from_to.q));
    } else {
      out << "EDGE3 " << e.from << ' ' << e.to;
      for (int k = 0; k < 3; ++k) put(out, e.T_from_to.p_m[k]);
      const geo::RollPitchYaw a = geo::roll_pitch_yaw(e.T_from_to.q);
      put(out, a.roll_rad);
      put(out, a.pitch_rad);
      put(out, a.yaw_rad);
    }
    put_upper(out, R);
    out << '\n';
    for (const std::size_t k : after_edge[i]) {
      const auto& o = g.observations[k];
      const std::string owhat =
          "observation of landmark " + std::to_string(o.landmark) + " from pose " + std::to_string(o.pose);
      out << (planar ? "LANDMARK " : "POINT3 ") << o.pose << ' ' << landmark_number.at(o.landmark);
      for (int c = 0; c < (planar ? 2 : 3); ++c) put(out, o.p_body_m[c]);
      const Eigen::MatrixXd info =
          planar ? Eigen::MatrixXd(o.information.topLeftCorner<2, 2>()) : Eigen::MatrixXd(o.information);
      put_upper(out, sqrt_information(info, owhat));
      out << '\n';
    }
  }
  finish_stream(out, GraphFormat::kIsam);
}

void write_graph(const PoseGraph& graph, std::ostream& out, GraphFormat format) {
  switch (format) {
    case GraphFormat::kG2o:
      return write_g2o(graph, out);
    case GraphFormat::kToro:
      return write_toro(graph, out);
    case GraphFormat::kIsam:
      return write_isam(graph, out);
  }
}

void write_graph(const PoseGraph& graph, const std::filesystem::path& path, GraphFormat format) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out)
    throw core::OutputError("write_graph: cannot create " + path.string() + ": " + std::strerror(errno));
  try {
    write_graph(graph, out, format);
  } catch (const core::OutputError&) {
    throw core::OutputError("write_graph: writing " + path.string() + " failed: " + std::strerror(errno));
  }
  out.close();
  if (!out)
    throw core::OutputError("write_graph: closing " + path.string() + " failed: " + std::strerror(errno));
}

}  // namespace auvkit::posegraph
