// libFuzzer entry point for the MCAP readers and recovery. Build with clang -fsanitize=fuzzer,address
// (the lead wires the target); under ctest, fuzz_corpus_test.cpp runs it over the conformance corpus and
// mutations of it.
//
// Besides not crashing, it checks the invariants the readers promise on any input:
//  - StreamReader throws only core::InputError, and only from its constructor (bad magic);
//  - a seekable and a non-seekable source give the same messages and the same damage offset;
//  - the indexed reader throws from open() only on bad magic, and never while reading messages;
//  - recover() writes a file that reads back complete, undamaged and indexed, with exactly the messages
//    the streamed reader returned.
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "core/error.h"
#include "core/io.h"
#include "log/mcap.h"

namespace {

[[noreturn]] void violated(const char* what) {
  std::fprintf(stderr, "fuzz_stream_reader: invariant violated: %s\n", what);
  std::abort();
}

struct StreamOutcome {
  bool opened = false;
  uint64_t messages = 0;
  uint64_t bytes = 0;
  std::optional<auvkit::log::Damage> damage;
};

StreamOutcome stream(std::span<const std::byte> input, bool seekable) {
  using namespace auvkit;
  StreamOutcome out;
  core::MemorySource source(input, "<fuzz>", seekable);
  try {
    log::ReaderOptions options;
    options.max_record_bytes = 64 << 20;  // keep the fuzzer's memory small
    log::StreamReader reader(source, options);
    out.opened = true;
    while (auto record = reader.next_record()) {
      if (const auto* m = std::get_if<log::Message>(&*record)) {
        ++out.messages;
        out.bytes += m->data.size();
      }
    }
    out.damage = reader.damage();
  } catch (const core::InputError&) {
    if (out.opened) violated("StreamReader threw after its constructor");
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {  // NOLINT: libFuzzer's name
  using namespace auvkit;
  std::span<const std::byte> input(reinterpret_cast<const std::byte*>(data), size);

  StreamOutcome piped = stream(input, false);
  StreamOutcome seekable = stream(input, true);
  if (piped.opened != seekable.opened || piped.messages != seekable.messages ||
      piped.bytes != seekable.bytes || piped.damage.has_value() != seekable.damage.has_value() ||
      (piped.damage && piped.damage->offset != seekable.damage->offset)) {
    violated("seekable and non-seekable sources disagree");
  }

  try {
    core::MemorySource source(input, "<fuzz>", true);
    log::ReaderOptions options;
    options.max_record_bytes = 64 << 20;
    auto reader = log::IndexedReader::open(source, options);
    // (Log-time order is not checked here: it rests on the chunk indexes' time ranges, which a crafted
    // file without CRCs can misstate. The unit tests check the order on honest files.)
    if (reader->has_index()) reader->read_messages({}, [](const log::MessageView&) { return true; });
  } catch (const core::InputError&) {
    if (piped.opened) violated("IndexedReader::open threw on input the StreamReader accepted");
  }

  if (!piped.opened) return 0;
  core::MemorySource source(input, "<fuzz>", false);
  core::MemorySink sink;
  log::WriterOptions options;
  options.chunk_size = 64 << 10;
  log::ReaderOptions reader_options;
  reader_options.max_record_bytes = 64 << 20;
  log::RecoverSummary summary = log::recover(source, sink, options, reader_options);
  if (summary.messages != piped.messages) violated("recover kept a different number of messages");

  core::MemorySource again(sink.bytes(), "<recovered>", false);
  log::StreamReader check(again);
  uint64_t messages = 0;
  log::MessageView view;
  while (check.next_message(view)) ++messages;
  if (check.damage() || !check.complete()) violated("recovered file does not read back cleanly");
  if (messages != piped.messages) violated("recovered file has a different number of messages");
  core::MemorySource file(sink.bytes(), "<recovered>", true);
  auto indexed = log::IndexedReader::open(file);
  if (!indexed->has_index()) violated("recovered file is not indexed");
  uint64_t via_index = indexed->read_messages({}, [](const log::MessageView&) { return true; });
  if (via_index != messages) violated("recovered file's index misses messages");
  return 0;
}
