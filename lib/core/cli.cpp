#include "core/cli.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <iostream>
#include <nlohmann/json.hpp>

namespace auvkit::core {
namespace {

// Thrown inside the parser when --help, --help-json or --version ends parsing early.
struct EarlyExit {
  enum Kind { kHelp, kHelpJson, kVersion } kind;
};

// The options every tool has; the tool's own table is appended after them in --help.
OptionTable standard_options(const ToolSpec& spec) {
  OptionTable t;
  if (spec.writes_output) {
    t.add({.key = "output", .flag = "output", .short_flag = 'o', .default_value = "-",
           .help = "output file; '-' = standard output (written to FILE.tmp.PID, renamed when complete)",
           .unit = "FILE"});
  }
  t.add({.key = "config", .flag = "config",
         .help = "read options from a config file (key = value lines, [section] prefixes, or JSON)",
         .unit = "FILE"});
  t.add({.key = "set", .flag = "set",
         .help = "set one option, key=value (repeatable; overrides the config file)", .unit = "KEY=VALUE"});
  t.flag("quiet", "quiet", 'q', "no progress bar and no messages except errors");
  t.flag("json", "json", 0, "print a machine-readable summary as JSON (on standard output, or standard error when the data goes there)");
  t.flag("help", "help", 'h', "show this help and exit");
  t.flag("help_json", "help-json", 0, "print the option table as JSON and exit");
  t.flag("version", "version", 0, "print the version and exit");
  return t;
}

}  // namespace

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }
bool stdout_is_terminal() { return ::isatty(STDOUT_FILENO) == 1; }

std::string version_string() { return std::string("auvkit ") + AUVKIT_VERSION; }

std::string help_text(const ToolSpec& spec) {
  std::string s = spec.name + " - " + spec.purpose + "\n\nUsage: " + spec.name + " " + spec.usage + "\n";
  if (!spec.details.empty()) s += "\n" + spec.details + "\n";
  if (!spec.options.specs().empty()) s += "\nOptions:\n" + spec.options.help_text();
  s += "\nCommon options:\n" + standard_options(spec).help_text();
  if (!spec.examples.empty()) {
    s += "\nExamples:\n";
    for (const auto& e : spec.examples) s += "  " + e + "\n";
  }
  s += "\nExit codes: 0 success, 1 failure, 2 usage error, 3 bad input, 4 finished with skipped records.\n";
  return s;
}

bool parse_command_line(const ToolSpec& spec, const std::vector<std::string>& args, Invocation& out) {
  const OptionTable std_opts = standard_options(spec);
  out.tool = spec.name;
  out.arguments = args;
  std::vector<std::string> sets;
  std::string config;
  bool only_positional = false;

  auto needs_value = [](const OptionSpec& o) { return o.type != OptionType::kBool; };
  auto apply = [&](const OptionSpec& o, bool is_std, const std::string& value) {
    if (!is_std) {
      out.options.set(o.key, value, OptionSource::kCommandLine);
      return;
    }
    if (o.key == "output") out.output = value;
    else if (o.key == "config") config = value;
    else if (o.key == "set") sets.push_back(value);
    else if (o.key == "quiet") out.quiet = true;
    else if (o.key == "json") out.json = true;
    else if (o.key == "help") throw EarlyExit{EarlyExit::kHelp};
    else if (o.key == "help_json") throw EarlyExit{EarlyExit::kHelpJson};
    else if (o.key == "version") throw EarlyExit{EarlyExit::kVersion};
  };

  try {
    for (size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (only_positional || a == "-" || a.empty() || a[0] != '-') {
        if (!spec.reads_inputs) throw UsageError("unexpected argument '" + a + "'");
        out.inputs.push_back(a);
        continue;
      }
      if (a == "--") {
        only_positional = true;
        continue;
      }
      const OptionSpec* o = nullptr;
      bool is_std = false;
      std::string value;
      bool has_inline = false;
      if (a.rfind("--", 0) == 0) {
        std::string name = a.substr(2);
        auto eq = name.find('=');
        if (eq != std::string::npos) {
          value = name.substr(eq + 1);
          name.resize(eq);
          has_inline = true;
        }
        o = spec.options.find_flag(name);
        if (!o) {
          o = std_opts.find_flag(name);
          is_std = o != nullptr;
        }
        if (!o) throw UsageError("unknown option '--" + name + "' (see --help)");
      } else {
        if (a.size() != 2) throw UsageError("unknown option '" + a + "' (see --help)");
        o = spec.options.find_short(a[1]);
        if (!o) {
          o = std_opts.find_short(a[1]);
          is_std = o != nullptr;
        }
        if (!o) throw UsageError("unknown option '" + a + "' (see --help)");
      }
      if (needs_value(*o)) {
        if (!has_inline) {
          if (i + 1 >= args.size()) throw UsageError("option '" + a + "' needs a value");
          value = args[++i];
        }
      } else if (!has_inline) {
        value = "true";
      }
      apply(*o, is_std, value);
    }
  } catch (const EarlyExit& early) {
    if (early.kind == EarlyExit::kHelp) std::cout << help_text(spec);
    else if (early.kind == EarlyExit::kHelpJson)
      std::cout << nlohmann::json{{"tool", spec.name}, {"purpose", spec.purpose}, {"usage", spec.usage},
                                  {"examples", spec.examples}, {"options", spec.options.to_json()},
                                  {"common_options", std_opts.to_json()}}
                       .dump(2)
                << "\n";
    else std::cout << spec.name << " (" << version_string() << ")\n";
    return false;
  }

  // Precedence: defaults < config file < --set < dedicated flags (OptionValues enforces it).
  if (!config.empty()) out.options.load_config_file(config);
  for (const auto& s : sets) out.options.set_assignment(s, OptionSource::kSet);

  if (spec.reads_inputs) {
    if (out.inputs.empty() && spec.min_inputs == 0) out.inputs.push_back("-");
    if (static_cast<int>(out.inputs.size()) < spec.min_inputs) {
      throw UsageError("expected at least " + std::to_string(spec.min_inputs) + " input(s) (see --help)");
    }
    if (spec.max_inputs >= 0 && static_cast<int>(out.inputs.size()) > spec.max_inputs) {
      throw UsageError("expected at most " + std::to_string(spec.max_inputs) + " input(s) (see --help)");
    }
    int stdin_count = 0;
    for (const auto& in : out.inputs) stdin_count += (in == "-");
    if (stdin_count > 1) throw UsageError("standard input ('-') can be given only once");
  }
  return true;
}

int run_tool(const ToolSpec& spec, int argc, char** argv, const std::function<ExitCode(Invocation&)>& body) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return run_tool(spec, args, body);
}

int run_tool(const ToolSpec& spec, const std::vector<std::string>& args,
             const std::function<ExitCode(Invocation&)>& body) {
  // A closed pipe must end the tool quietly: take EPIPE as an error code (BrokenPipe), not a signal.
  std::signal(SIGPIPE, SIG_IGN);
  const std::string& name = spec.name;
  try {
    Invocation inv(spec.options);
    if (!parse_command_line(spec, args, inv)) return 0;
    return static_cast<int>(body(inv));
  } catch (const BrokenPipe&) {
    return 0;
  } catch (const UsageError& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return static_cast<int>(ExitCode::kUsage);
  } catch (const InputError& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return static_cast<int>(ExitCode::kBadInput);
  } catch (const OutputError& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return static_cast<int>(ExitCode::kFailure);
  } catch (const std::exception& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return static_cast<int>(ExitCode::kFailure);
  }
}

int run_subcommands(const std::string& tool, const std::string& purpose, const std::vector<Subcommand>& subs,
                    int argc, char** argv) {
  auto overview = [&]() {
    std::string s = tool + " - " + purpose + "\n\nUsage: " + tool + " COMMAND [options] ...\n\nCommands:\n";
    size_t width = 0;
    for (const auto& sub : subs) width = std::max(width, sub.spec.name.size() - sub.spec.name.find(' '));
    for (const auto& sub : subs) {
      std::string n = "  " + sub.spec.name.substr(sub.spec.name.find(' ') + 1);
      n.resize(width + 3, ' ');
      s += n + sub.spec.purpose + "\n";
    }
    s += "\n'" + tool + " COMMAND --help' shows a command's options and examples.\n";
    return s;
  };
  if (argc < 2) {
    std::cerr << overview();
    return static_cast<int>(ExitCode::kUsage);
  }
  std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << overview();
    return 0;
  }
  if (cmd == "--version") {
    std::cout << tool << " (" << version_string() << ")\n";
    return 0;
  }
  for (const auto& sub : subs) {
    if (sub.spec.name == tool + " " + cmd) return run_tool(sub.spec, argc - 1, argv + 1, sub.body);
  }
  std::cerr << tool << ": unknown command '" << cmd << "'\n\n" << overview();
  return static_cast<int>(ExitCode::kUsage);
}

}  // namespace auvkit::core
