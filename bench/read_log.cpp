// read_log: reads a .auv file the way a streaming consumer does and prints one JSON line with what it
// read, how long it took and how much memory it needed, so that scripts/bench.sh can time it beside
// `cat` and @mcap/core, and show that memory does not grow with the file.
//
//   read_log FILE                 StreamReader front to back, every message's bytes read (bench::touch)
//   read_log FILE --window-s 60   IndexedReader: the window of that length centred on the file's time span
//
// Exit code 3 when the file is damaged, incomplete, or the messages read disagree with its Statistics
// (a benchmark must never time a reader that stopped early).
#include <chrono>
#include <cstdio>
#include <exception>

#include "bench_data.h"
#include "log/indexed_reader.h"
#include "log/stream_reader.h"

using namespace auvkit;

namespace {

int stream(const std::string& path) {
  const auto started = std::chrono::steady_clock::now();
  auto source = core::open_file_source(path);
  log::StreamReader reader(*source);
  log::MessageView view;
  uint64_t messages = 0, payload = 0, sum = 0;
  while (reader.next_message(view)) {
    ++messages;
    payload += view.data.size();
    sum ^= bench::touch(view.data);
  }
  while (reader.next_record()) {
  }  // the summary after the last message: reading it checks the summary CRC and the trailing magic
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const bool complete = reader.complete() && !reader.damage();
  const bool counts_match = reader.statistics() && reader.statistics()->message_count == messages;
  std::printf(
      "{\"program\":\"read_log\",\"mode\":\"stream\",\"file\":%s,\"messages\":%llu,\"payload_bytes\":%llu,"
      "\"file_bytes\":%llu,\"chunks\":%llu,\"seconds\":%.6f,\"file_MBps\":%.1f,\"max_buffered_bytes\":%zu,"
      "\"vm_hwm_kb\":%llu,\"complete\":%s,\"counts_match\":%s,\"touch\":%llu%s}\n",
      bench::json_string(path).c_str(), static_cast<unsigned long long>(messages),
      static_cast<unsigned long long>(payload), static_cast<unsigned long long>(reader.position()),
      static_cast<unsigned long long>(reader.chunks_read()), seconds,
      static_cast<double>(reader.position()) / seconds / 1e6, reader.max_buffered_bytes(),
      static_cast<unsigned long long>(bench::peak_rss_kb()), complete ? "true" : "false",
      counts_match ? "true" : "false", static_cast<unsigned long long>(sum & 0xFF),
      reader.damage() ? (",\"damage\":" + bench::json_string(log::to_string(*reader.damage()))).c_str() : "");
  return complete && counts_match ? 0 : 3;
}

int window(const std::string& path, double window_s) {
  const auto started = std::chrono::steady_clock::now();
  auto source = core::open_file_source(path);
  auto reader = log::IndexedReader::open(*source);
  if (!reader->has_index() || !reader->statistics()) {
    std::fprintf(stderr, "read_log: %s: no usable index: %s\n", path.c_str(),
                 reader->index_problem().c_str());
    return 3;
  }
  const auto& st = *reader->statistics();
  // The window [mid - w/2, mid + w/2) around the middle of the file's time span.
  const uint64_t mid_ns = st.message_start_time + (st.message_end_time - st.message_start_time) / 2;
  const auto half_ns = static_cast<uint64_t>(window_s * 0.5e9);
  log::ReadFilter filter;
  filter.start_ns = mid_ns - half_ns;
  filter.end_ns = mid_ns + half_ns;
  uint64_t messages = 0, payload = 0, sum = 0, outside = 0;
  reader->read_messages(filter, [&](const log::MessageView& m) {
    ++messages;
    payload += m.data.size();
    sum ^= bench::touch(m.data);
    if (m.log_time < filter.start_ns || m.log_time >= filter.end_ns) ++outside;
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const bool ok = messages > 0 && outside == 0 && reader->damaged_chunks() == 0;
  std::printf(
      "{\"program\":\"read_log\",\"mode\":\"window\",\"file\":%s,\"window_s\":%.3f,\"start_ns\":%llu,"
      "\"end_ns\":%llu,\"messages\":%llu,\"payload_bytes\":%llu,\"chunks_decompressed\":%llu,"
      "\"chunks_in_file\":%zu,\"seconds\":%.6f,\"max_buffered_bytes\":%zu,\"vm_hwm_kb\":%llu,\"ok\":%s,"
      "\"touch\":%llu}\n",
      bench::json_string(path).c_str(), window_s, static_cast<unsigned long long>(filter.start_ns),
      static_cast<unsigned long long>(filter.end_ns), static_cast<unsigned long long>(messages),
      static_cast<unsigned long long>(payload),
      static_cast<unsigned long long>(reader->chunks_decompressed()), reader->chunk_indexes().size(), seconds,
      reader->max_buffered_bytes(), static_cast<unsigned long long>(bench::peak_rss_kb()),
      ok ? "true" : "false", static_cast<unsigned long long>(sum & 0xFF));
  return ok ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const bench::Flags flags = bench::parse_flags(argc, argv, {"window-s"});
    if (flags.positional.size() != 1) {
      std::fprintf(stderr, "usage: read_log FILE [--window-s SECONDS]\n");
      return 2;
    }
    if (flags.values.count("window-s")) return window(flags.positional[0], flags.get_double("window-s", 60));
    return stream(flags.positional[0]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "read_log: %s\n", e.what());
    return 1;
  }
}
