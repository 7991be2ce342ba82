// make_log: writes a benchmark .auv of a given mission length or file size (see bench_data.h) and
// prints one JSON line: what was written and how fast (the writer plus the file system's write path;
// the mission's generation is done before the clock starts).
//
//   make_log OUT.auv [--compression zstd] [--duration-s S | --size-mb MB] [--unique-s 120]
//            [--chunk-size BYTES] [--zstd-level N]
#include <chrono>
#include <cstdio>
#include <exception>

#include "bench_data.h"
#include "log/records.h"

using namespace auvkit;

int main(int argc, char** argv) {
  try {
    const bench::Flags flags = bench::parse_flags(
        argc, argv, {"compression", "duration-s", "size-mb", "unique-s", "chunk-size", "zstd-level"});
    if (flags.positional.size() != 1) {
      std::fprintf(stderr,
                   "usage: make_log OUT.auv [--compression none|lz4|zstd] [--duration-s S | --size-mb MB] "
                   "[--unique-s 120] [--chunk-size BYTES] [--zstd-level N]\n");
      return 2;
    }
    log::WriterOptions options;
    options.compression = log::parse_compression(flags.get("compression", "zstd"));
    options.chunk_size =
        static_cast<uint64_t>(flags.get_double("chunk-size", static_cast<double>(options.chunk_size)));
    options.zstd_level = static_cast<int>(flags.get_double("zstd-level", options.zstd_level));
    bench::ReplayLimit limit;
    if (flags.values.count("size-mb")) {
      limit.file_bytes = static_cast<uint64_t>(flags.get_double("size-mb", 0) * 1e6);
    } else {
      limit.mission_s = flags.get_double("duration-s", 600);
    }

    const bench::Mission mission = bench::capture_mission(flags.get_double("unique-s", 120));
    const auto started = std::chrono::steady_clock::now();
    auto sink = core::open_file_sink(flags.positional[0]);
    const bench::ReplayResult r = bench::replay_mission(mission, *sink, options, limit);
    sink->commit();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

    std::printf(
        "{\"program\":\"make_log\",\"file\":%s,\"compression\":\"%s\",\"messages\":%llu,\"payload_bytes\":%"
        "llu,"
        "\"file_bytes\":%llu,\"mission_s\":%.3f,\"start_ns\":%llu,\"end_ns\":%llu,\"seconds\":%.6f,"
        "\"payload_MBps\":%.1f,\"realtime_x\":%.1f}\n",
        bench::json_string(flags.positional[0]).c_str(),
        bench::compression_label(options.compression).c_str(), static_cast<unsigned long long>(r.messages),
        static_cast<unsigned long long>(r.payload_bytes), static_cast<unsigned long long>(r.file_bytes),
        r.mission_s, static_cast<unsigned long long>(r.start_ns), static_cast<unsigned long long>(r.end_ns),
        seconds, static_cast<double>(r.payload_bytes) / seconds / 1e6, r.mission_s / seconds);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_log: %s\n", e.what());
    return 1;
  }
}
