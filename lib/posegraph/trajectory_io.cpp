// TUM and KITTI trajectory text files.
#include "posegraph/trajectory_io.h"

#include <Eigen/Dense>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <system_error>

#include "core/error.h"

namespace auvkit::posegraph {
namespace {

void put(std::ostream& out, double value, bool first = false) {
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  if (!first) out << ' ';
  out.write(buffer, ptr - buffer);
}

// stamp_ns as seconds with 9 decimals, exactly: 1700000000123456789 -> "1700000000.123456789".
std::string seconds_text(std::uint64_t stamp_ns) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%llu.%09llu",
                static_cast<unsigned long long>(stamp_ns / 1000000000ULL),
                static_cast<unsigned long long>(stamp_ns % 1000000000ULL));
  return buffer;
}

void put_tum_pose(std::ostream& out, const geo::Pose3& T) {
  for (int i = 0; i < 3; ++i) put(out, T.p_m[i]);
  for (int i = 0; i < 4; ++i) put(out, T.q.coeffs()[i]);  // qx qy qz qw
  out << '\n';
}

void put_kitti_pose(std::ostream& out, const geo::Pose3& T) {
  const Eigen::Matrix3d R = T.q.normalized().toRotationMatrix();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) put(out, R(r, c), r == 0 && c == 0);
    put(out, T.p_m[r]);
  }
  out << '\n';
}

void check_stream(std::ostream& out, const char* what) {
  out.flush();
  if (!out) throw core::OutputError(std::string(what) + ": writing failed");
}

template <typename Write>
void to_file(const std::filesystem::path& path, const char* what, Write write) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out)
    throw core::OutputError(std::string(what) + ": cannot create " + path.string() + ": " +
                            std::strerror(errno));
  write(out);
  out.close();
  if (!out) throw core::OutputError(std::string(what) + ": writing " + path.string() + " failed");
}

struct Fields {
  std::size_t line = 0;
  std::uint64_t offset = 0;
  std::vector<double> values;
};

// Reads whitespace-separated numbers per line, skipping blank and '#' lines; each line must have
// `count` finite numbers.
template <typename Visit>
void for_each_line(std::istream& in, const std::string& name, std::size_t count, Visit visit) {
  std::string text;
  Fields f;
  std::uint64_t offset = 0;
  while (std::getline(in, text)) {
    ++f.line;
    f.offset = offset;
    offset += text.size() + 1;
    std::size_t i = 0;
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i == text.size() || text[i] == '#') continue;
    f.values.clear();
    auto error = [&](const std::string& what) {
      throw core::InputError(name, f.offset, "line " + std::to_string(f.line) + ": " + what);
    };
    while (i < text.size()) {
      std::size_t end = i;
      while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
      std::string_view token(text.data() + i, end - i);
      if (!token.empty() && token[0] == '+') token.remove_prefix(1);
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
      if (ec != std::errc() || ptr != token.data() + token.size() || token.empty())
        error("field " + std::to_string(f.values.size() + 1) + " ('" + std::string(text, i, end - i) +
              "') is not a number");
      if (!std::isfinite(v))
        error("field " + std::to_string(f.values.size() + 1) + " ('" + std::string(text, i, end - i) +
              "') is not finite");
      f.values.push_back(v);
      i = end;
      while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    }
    if (f.values.size() != count)
      error("expected " + std::to_string(count) + " numbers, found " + std::to_string(f.values.size()));
    visit(f, error);
  }
}

std::ifstream open(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw core::InputError(path.string(), std::nullopt, std::string("cannot open: ") + std::strerror(errno));
  return in;
}

}  // namespace

void write_tum(const PoseGraph& graph, std::ostream& out) {
  for (const auto& v : graph.poses()) {
    if (v.stamp_ns)
      out << seconds_text(*v.stamp_ns);
    else
      out << v.id;
    put_tum_pose(out, v.T_world_body);
  }
  check_stream(out, "write_tum");
}

void write_tum(const std::vector<StampedPose>& poses, std::ostream& out) {
  for (const auto& [stamp, T] : poses) {
    put(out, stamp, true);
    put_tum_pose(out, T);
  }
  check_stream(out, "write_tum");
}

void write_kitti(const PoseGraph& graph, std::ostream& out) {
  for (const auto& v : graph.poses()) put_kitti_pose(out, v.T_world_body);
  check_stream(out, "write_kitti");
}

void write_kitti(const std::vector<StampedPose>& poses, std::ostream& out) {
  for (const auto& p : poses) put_kitti_pose(out, p.second);
  check_stream(out, "write_kitti");
}

void write_tum(const PoseGraph& graph, const std::filesystem::path& path) {
  to_file(path, "write_tum", [&](std::ostream& out) { write_tum(graph, out); });
}
void write_tum(const std::vector<StampedPose>& poses, const std::filesystem::path& path) {
  to_file(path, "write_tum", [&](std::ostream& out) { write_tum(poses, out); });
}
void write_kitti(const PoseGraph& graph, const std::filesystem::path& path) {
  to_file(path, "write_kitti", [&](std::ostream& out) { write_kitti(graph, out); });
}
void write_kitti(const std::vector<StampedPose>& poses, const std::filesystem::path& path) {
  to_file(path, "write_kitti", [&](std::ostream& out) { write_kitti(poses, out); });
}

std::vector<StampedPose> read_tum(std::istream& in, const std::string& name) {
  std::vector<StampedPose> out;
  for_each_line(in, name, 8, [&](const Fields& f, const auto& error) {
    const auto& v = f.values;
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (!(norm > 1e-12))
      error("the quaternion has norm " + std::to_string(norm) + ", which is not a rotation");
    q.coeffs() /= norm;
    geo::Pose3 T;
    T.q = q;
    T.p_m = {v[1], v[2], v[3]};
    out.emplace_back(v[0], T);
  });
  return out;
}

std::vector<StampedPose> read_kitti(std::istream& in, const std::string& name) {
  std::vector<StampedPose> out;
  for_each_line(in, name, 12, [&](const Fields& f, const auto& error) {
    const auto& v = f.values;
    Eigen::Matrix3d R;
    R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
    const double det = R.determinant();
    if (orthogonality > 1e-3 || std::abs(det - 1.0) > 1e-3)
      error("the 3x3 block is not a rotation (|R^T R - I| = " + std::to_string(orthogonality) +
            ", det = " + std::to_string(det) + ")");
    // Nearest rotation (polar factor) before the quaternion, so that printed digits do not bias it.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d Rn = svd.matrixU() * svd.matrixV().transpose();
    geo::Pose3 T;
    T.q = Eigen::Quaterniond(Rn).normalized();
    T.p_m = {v[3], v[7], v[11]};
    out.emplace_back(static_cast<double>(out.size()), T);
  });
  return out;
}

std::vector<StampedPose> read_tum(const std::filesystem::path& path) {
  auto in = open(path);
  return read_tum(in, path.string());
}
std::vector<StampedPose> read_kitti(const std::filesystem::path& path) {
  auto in = open(path);
  return read_kitti(in, path.string());
}

}  // namespace auvkit::posegraph
