// sonar-decode: native logs (navigation text logs now; XTF, GSF, Kongsberg .all, Oculus to come) into
// one .auv. Each input's format is recognised from its content by the decoder registry (lib/decode), or
// forced with --format. Several inputs (the GNSS and depth files of one session) go into one output,
// interleaved by time; the output starts with the auvkit.mission record (origin from the first valid fix,
// or --origin) and a mounting record per sensor, and ends with this run's provenance.
// docs/tools/sonar-decode.md.
#pragma once

#include "core/cli.h"

namespace auvkit::tools {

// The tool's spec: its own options, the writer options and every decoder's options (--set nav.csv.*).
// Lives for the whole program (an Invocation points into its option table).
const core::ToolSpec& sonar_decode_spec();

// Decodes inv.inputs into inv.output. Returns kSuccess, or kSkippedRecords when damaged records were
// skipped. Throws core::InputError (exit 3) when an input is empty or no decoder recognises it (before
// anything is written), core::UsageError for bad options.
core::ExitCode run_sonar_decode(core::Invocation& inv);

// main(): run_tool(sonar_decode_spec(), ...).
int sonar_decode_main(int argc, char** argv);

}  // namespace auvkit::tools
