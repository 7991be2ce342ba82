// auvlog: look at, cut, convert, combine, check and repair .auv files. Each command is a library call;
// apps/auvlog/main.cpp only dispatches (docs/tools/auvlog.md).
#pragma once

#include <vector>

#include "core/cli.h"

namespace auvkit::tools {

// The commands, each with its spec (options, examples) and body.
std::vector<core::Subcommand> auvlog_commands();

// Runs `auvlog <args>` (args without the program name); the exit code.
int run_auvlog(int argc, char** argv);

}  // namespace auvkit::tools
