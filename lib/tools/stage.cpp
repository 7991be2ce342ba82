#include "tools/stage.h"

#include <unordered_map>

#include "core/progress.h"
#include "msg/proto_io.h"
#include "tools/log_io.h"
#include "tools/log_reader.h"

namespace auvkit::tools {
namespace {

class WriterEmit final : public Emit {
 public:
  explicit WriterEmit(log::McapWriter& writer) : out_(writer) {}
  void write(std::string_view topic, uint64_t log_time_ns, const google::protobuf::Message& message) override {
    out_.write(topic, log_time_ns, message);
    ++count_;
  }
  uint64_t count() const { return count_; }

 private:
  msg::ProtoWriter out_;
  uint64_t count_ = 0;
};

}  // namespace

void add_stage_options(core::OptionTable& table) {
  table.add({.key = "pass_through", .flag = "pass-through", .type = core::OptionType::kChoice,
         .default_value = "all",
         .help = "copy the input's channels to the output (all) or write only what this tool adds (none)",
         .choices = {"all", "none"}});
  table.add({.key = "drop", .flag = "drop",
         .help = "do not pass through topics matching this regular expression (repeatable)", .unit = "REGEX",
         .repeatable = true});
  table.flag("drop_consumed", "drop-consumed", 0, "do not pass through the channels this tool reads");
  add_writer_options(table);
}

void run_stage(const core::Invocation& inv, Stage& stage, core::RunSummary& summary) {
  const bool pass_all = inv.options.get_string("pass_through") == "all";
  const bool drop_consumed = inv.options.get_bool("drop_consumed");
  const TopicFilter drop(inv.options.get_list("drop"));
  LogOutput out(inv, writer_options(inv.options));
  WriterEmit emit(out.writer());
  uint64_t in_count = 0, passed = 0;
  for (const auto& path : inv.inputs) {
    LogInput in(path);
    FilteredReader reader(in, {}, /*use_index=*/false,
                          {[&](const log::Metadata& m) {
                             stage.on_metadata(m);
                             out.pass_metadata(m);
                           },
                           [&](auto name, auto type, auto lt, auto ct, auto data) {
                             if (pass_all) out.pass_attachment(name, type, lt, ct, data);
                           }});
    // Decided once per channel: the channel pointer is stable for the reader's life.
    struct Route {
      bool consumed;
      bool passed;
    };
    std::unordered_map<const log::Channel*, Route> routes;
    auto progress = core::Progress::for_terminal(path, inv.quiet);
    log::MessageView m;
    while (reader.next(m)) {
      ++in_count;
      auto it = routes.find(m.channel);
      if (it == routes.end()) {
        Route r;
        r.consumed = stage.consumes(*m.channel, m.schema);
        r.passed = pass_all && !(drop_consumed && r.consumed) && (drop.empty() || !drop.matches(m.channel->topic));
        it = routes.emplace(m.channel, r).first;
      }
      if (it->second.passed) {
        out.write(m);
        ++passed;
      }
      if (it->second.consumed) stage.on_message(m, emit);
      progress.update(in.source().position(), in.seekable() ? in.source().size() : 0);
    }
    if (auto d = reader.damage()) summary.skipped(path, d->offset, d->what);
    out.add_input(in.digest());
  }
  stage.finish(emit);
  summary.set("messages_in", in_count);
  summary.set("passed_through", passed);
  summary.set("emitted", emit.count());
  out.finish(summary);
}

}  // namespace auvkit::tools
