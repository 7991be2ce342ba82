// The command-line conventions every auvkit tool follows (DESIGN.md), in one place:
//   tool [options] [INPUT ...]      no input or "-" = standard input
//   -o FILE                         or standard output; binary output refuses a terminal
//   --help, --help-json, --version, --config FILE, --set key=value, -q, --json
//   exit codes 0/1/2/3/4, quiet exit on a closed pipe, errors prefixed with the tool's name.
// A tool's main() is a ToolSpec plus a body that calls the library (STYLE.md §1).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/options.h"

namespace auvkit::core {

struct ToolSpec {
  std::string name;     // "auvlog info"
  std::string purpose;  // one line
  std::string usage;    // "[options] [INPUT ...]"
  std::vector<std::string> examples;  // shell lines, shown by --help
  std::string details;                // optional paragraph after the purpose
  OptionTable options;                // the tool's own options (standard ones are added by the CLI)
  bool reads_inputs = true;           // positional INPUT arguments
  int min_inputs = 0;                 // 0: none given means standard input
  int max_inputs = -1;                // -1: any number
  bool writes_output = true;          // -o FILE
  bool binary_output = true;          // refuses a terminal on standard output
};

// One parsed command line.
struct Invocation {
  std::string tool;
  std::vector<std::string> arguments;  // argv[1..], verbatim, for provenance
  std::vector<std::string> inputs;     // "-" for standard input
  std::string output = "-";
  bool quiet = false;
  bool json = false;
  OptionValues options;

  explicit Invocation(const OptionTable& table) : options(table) {}
};

// Parses argv against the spec. Returns nullopt-like false when it printed help/version (exit 0).
// Throws UsageError on a bad command line.
bool parse_command_line(const ToolSpec& spec, const std::vector<std::string>& args, Invocation& out);

std::string help_text(const ToolSpec& spec);
std::string version_string();  // "auvkit 0.1.0"

// Runs a tool body with the conventions: parsing, --help/--version, SIGPIPE handling, and one catch that
// maps errors to exit codes (UsageError 2, InputError 3, OutputError and others 1, BrokenPipe 0).
// The body returns the exit code (kSuccess, or kSkippedRecords when it skipped records).
int run_tool(const ToolSpec& spec, int argc, char** argv, const std::function<ExitCode(Invocation&)>& body);
// Same with arguments already split (subcommands, tests).
int run_tool(const ToolSpec& spec, const std::vector<std::string>& args,
             const std::function<ExitCode(Invocation&)>& body);

// Subcommand dispatch for tools like auvlog: "auvlog info FILE" -> the "info" spec.
struct Subcommand {
  ToolSpec spec;
  std::function<ExitCode(Invocation&)> body;
};
int run_subcommands(const std::string& tool, const std::string& purpose, const std::vector<Subcommand>& subs,
                    int argc, char** argv);

bool stderr_is_terminal();
bool stdout_is_terminal();

}  // namespace auvkit::core
