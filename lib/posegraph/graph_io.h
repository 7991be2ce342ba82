// Pose-graph files: g2o, TORO and iSAM text formats, read into and written from a PoseGraph
// (posegraph/graph.h). The grammars, the information-matrix conventions of each format and what is not
// supported are in docs/slam/graph_files.md.
//
// Contract of every reader:
// - The result uses graph.h's conventions: poses T_world_body, edges T_from_to, information matrices in
//   the tangent order (x, y, theta) or (x, y, z, rx, ry, rz), whatever order or square-root form the file
//   used.
// - A malformed line (too few or too many numbers, not a number, NaN or infinity, a zero quaternion, an
//   unknown tag with skip_unknown_tags = false, an edge naming a vertex the file never states when it
//   states vertices, 2-D and 3-D records mixed) throws core::InputError naming the file, the byte offset
//   and "line N" with what was wrong. Nothing is silently skipped: skipped unknown tags are counted in the
//   GraphReadReport.
// - Files without vertex records (all iSAM files, some g2o files) get an initial guess composed from the
//   edges in file order (GraphReadReport::composed_initial_guess).
#pragma once

#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>

#include "posegraph/graph.h"

namespace auvkit::posegraph {

enum class GraphFormat { kG2o, kToro, kIsam };

// "g2o", "toro", "isam".
std::string to_string(GraphFormat format);
// The inverse of to_string (case-insensitive); throws core::UsageError naming the text and the choices.
GraphFormat parse_graph_format(const std::string& text);

// The format of a graph file: .g2o -> g2o; .graph / .toro -> TORO; .txt (and any other suffix) -> sniffed
// from the content (first tags; for a file of only EDGE2 lines, whether the first EDGE2's six numbers
// make a positive-definite TORO information matrix, else iSAM square-root information; see the docs).
// Throws core::UsageError naming the file when it cannot tell (or cannot open the file to sniff it).
GraphFormat graph_format_from_path(const std::filesystem::path& path);
// The sniffing rule on content alone (for streams); nullopt when no known tag appears.
std::optional<GraphFormat> sniff_graph_format(std::istream& in);

struct ReadOptions {
  // Lines whose tag the reader does not know are counted in GraphReadReport::skipped_tags and skipped
  // (true, default), or are an InputError naming the line (false, strict mode).
  bool skip_unknown_tags = true;

  // Nothing here can be out of range yet; kept so every options struct validates the same way.
  std::optional<std::string> check() const { return std::nullopt; }
};

// What a reader saw besides the graph.
struct GraphReadReport {
  GraphFormat format = GraphFormat::kG2o;
  std::size_t lines = 0;                            // lines in the file, blank and comment lines included
  std::size_t records = 0;                          // lines that became vertices or factors
  std::map<std::string, std::size_t> skipped_tags;  // unknown tag -> how many lines were skipped
  bool composed_initial_guess = false;              // the file had no pose vertices (see the docs)
  std::size_t equivalences = 0;                     // TORO EQUIV lines (each one edge, see kEquivInformation)
  // iSAM only: landmark l of the file has key landmark_key_offset + l (iSAM numbers poses and landmarks
  // separately; the PoseGraph has one key space). 0 for the other formats.
  Key landmark_key_offset = 0;

  std::size_t skipped_lines() const;
};

// A TORO "EQUIV i j" (i and j are the same pose) becomes a RelativePoseEdge i -> j with the identity
// measurement, this information times the identity (1 mm / 1 mrad standard deviation), kind
// kLoopClosure. The TORO writer writes exactly such edges back as EQUIV.
inline constexpr double kEquivInformation = 1e6;

// Reads a graph file; the format comes from graph_format_from_path() unless given.
PoseGraph read_graph(const std::filesystem::path& path, std::optional<GraphFormat> format = {},
                     const ReadOptions& options = {}, GraphReadReport* report = nullptr);

// Stream readers; `name` is the file name used in error messages and SourceRef.
PoseGraph read_graph(std::istream& in, const std::string& name, GraphFormat format,
                     const ReadOptions& options = {}, GraphReadReport* report = nullptr);
PoseGraph read_g2o(std::istream& in, const std::string& name, const ReadOptions& options = {},
                   GraphReadReport* report = nullptr);
PoseGraph read_toro(std::istream& in, const std::string& name, const ReadOptions& options = {},
                    GraphReadReport* report = nullptr);
PoseGraph read_isam(std::istream& in, const std::string& name, const ReadOptions& options = {},
                    GraphReadReport* report = nullptr);

// Writers. Numbers are written with 17 significant digits, so reading a written file gives back the same
// doubles. Throws core::UsageError when the graph holds what the format cannot express (TORO: 3-D graphs
// and landmarks; every format: priors, depth, roll-pitch, position, planar and camera factors; iSAM: an
// information matrix that is not positive definite) and core::OutputError when writing fails.
void write_graph(const PoseGraph& graph, const std::filesystem::path& path, GraphFormat format);
void write_graph(const PoseGraph& graph, std::ostream& out, GraphFormat format);
void write_g2o(const PoseGraph& graph, std::ostream& out);
void write_toro(const PoseGraph& graph, std::ostream& out);
void write_isam(const PoseGraph& graph, std::ostream& out);

}  // namespace auvkit::posegraph
