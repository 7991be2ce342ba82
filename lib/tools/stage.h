// A streaming pipeline stage and the loop that runs it, for the tools that read .auv and add to it
// (detect, track, map-export's streaming part, auv-runner replaying a log):
//
//   sonar-decode dive.xtf | detect | track > dive.auv
//
// run_stage() reads the inputs front to back (pipes work), hands every message to the stage in file
// order, passes the channels through that the stage does not consume (DESIGN.md: "a tool passes through
// the channels it does not consume unless told otherwise, and adds its own"), writes what the stage emits
// into the same output, carries the metadata over and records provenance. Memory is the stage's window
// plus one chunk (STYLE.md §6).
#pragma once

#include <google/protobuf/message.h>

#include <string_view>

#include "core/cli.h"
#include "core/summary.h"
#include "log/records.h"
#include "msg/proto_io.h"

namespace auvkit::tools {

// Where a stage's own messages go: the library's one sink interface.
using Emit = msg::MessageSink;

class Stage {
 public:
  virtual ~Stage() = default;
  // Channels the stage reads. Consumed channels are still passed through unless --drop-consumed.
  virtual bool consumes(const log::Channel& channel, const log::Schema* schema) const = 0;
  // Every message of a consumed channel, in file order. The view is valid only during the call.
  virtual void on_message(const log::MessageView& message, Emit& emit) = 0;
  // After the last message: flush what the stage still holds (tracks, windows).
  virtual void finish(Emit& /*emit*/) {}
  // Mission and mounting records reach the stage before the messages that follow them in the file.
  virtual void on_metadata(const log::Metadata& /*record*/) {}
};

// --pass-through all|none, --drop REGEX, --drop-consumed: on every stage tool, plus the writer options.
void add_stage_options(core::OptionTable& table);

// Runs the stage over inv.inputs (in the order given) into inv.output. Counts go into `summary`
// (messages_in, passed_through, emitted); damage in an input is reported there as skipped (exit 4),
// with everything before it processed.
void run_stage(const core::Invocation& inv, Stage& stage, core::RunSummary& summary);

}  // namespace auvkit::tools
