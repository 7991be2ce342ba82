// log_bench: Google Benchmark microbenchmarks of the .auv (MCAP) writer and readers on a realistic
// side-scan stream (bench_data.h), each beside a baseline doing the same job without the format:
//
//   Write/<c>          McapWriter, one 120 s stretch of mission into a NullSink (the writer's own cost)
//   Compress/<c>       the compressor alone (libzstd level 3 / liblz4 frame) over the same records, in
//                      chunk-sized blocks: the floor the writer's compressed modes stand on
//   Decompress/<c>     the decompressor alone over those blocks, into one reused buffer
//   StreamRead/<c>     StreamReader over the file <dir>/<c>.auv, every message's bytes read (touch)
//   StreamReadNoCrc/<c> the same with CRC validation off (how much of the cost is CRCs)
//   RawRead/<c>        read(2) of the same file in the reader's block size (1 MiB), bytes not looked
//                      at: what `cat FILE > /dev/null` does
//   RawReadTouch/<c>   the same, every byte read (touch) once
//   IndexedWindow/<c>  IndexedReader::open plus a 60 s window from the middle of the file
//
// Rates are per CPU second of the benchmark thread (user + system: the read(2) copies count), not per
// wall second, because the machines this runs on are shared. bytes_per_second is file bytes for the reads
// (comparable with cat) and message payload bytes for the writes; payload_Bps is always message payload;
// realtime_x is mission seconds per CPU second.
//
//   log_bench [--dir DIR] [--duration-s 6000] [google benchmark flags]
// Files missing from DIR (default: a temporary directory, removed at exit) are generated first with
// `duration-s` seconds of mission. Every file is read back and checked (message count against its
// Statistics, no damage) before anything is timed.
#include <benchmark/benchmark.h>
#include <lz4frame.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_data.h"
#include "log/indexed_reader.h"
#include "log/stream_reader.h"

using namespace auvkit;
namespace fs = std::filesystem;

namespace {

constexpr double kUniqueS = 120;                 // the write benchmarks' stretch of mission
constexpr double kWindowS = 60;                  // the indexed read's window
constexpr size_t kBlockBytes = size_t{1} << 20;  // = ReaderOptions::read_block_bytes' default

const std::vector<log::Compression> kCompressions = {log::Compression::kNone, log::Compression::kLz4,
                                                     log::Compression::kZstd};

struct BenchFile {
  std::string path;
  uint64_t file_bytes = 0;
  uint64_t messages = 0;
  uint64_t payload_bytes = 0;
  uint64_t start_ns = 0;
  uint64_t end_ns = 0;
  uint64_t window_messages = 0;  // expected in the indexed window, counted by streaming
};

// Streams the file and checks it against its own Statistics; throws when it does not read whole.
BenchFile check_file(const std::string& path) {
  BenchFile f;
  f.path = path;
  auto source = core::open_file_source(path);
  log::StreamReader reader(*source);
  log::MessageView view;
  std::vector<uint64_t> times;
  while (reader.next_message(view)) {
    ++f.messages;
    f.payload_bytes += view.data.size();
    times.push_back(view.log_time);
  }
  if (reader.damage()) throw std::runtime_error(path + ": " + log::to_string(*reader.damage()));
  if (!reader.complete() || !reader.statistics() || reader.statistics()->message_count != f.messages) {
    throw std::runtime_error(path + ": read " + std::to_string(f.messages) +
                             " messages, which does not match its Statistics (or the file is incomplete)");
  }
  f.file_bytes = reader.position();
  f.start_ns = reader.statistics()->message_start_time;
  f.end_ns = reader.statistics()->message_end_time;
  const uint64_t mid = f.start_ns + (f.end_ns - f.start_ns) / 2,
                 half = static_cast<uint64_t>(kWindowS * 0.5e9);
  for (uint64_t t : times) f.window_messages += (t >= mid - half && t < mid + half);
  return f;
}

void set_read_counters(benchmark::State& state, const BenchFile& f) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * f.file_bytes));
  state.counters["payload_Bps"] =
      benchmark::Counter(static_cast<double>(f.payload_bytes), benchmark::Counter::kIsIterationInvariantRate,
                         benchmark::Counter::kIs1000);
  state.counters["file_MB"] = static_cast<double>(f.file_bytes) / 1e6;
}

void stream_read(benchmark::State& state, const BenchFile& f, bool validate_crcs) {
  log::ReaderOptions options;
  options.validate_crcs = validate_crcs;
  for (auto _ : state) {
    auto source = core::open_file_source(f.path);
    log::StreamReader reader(*source, options);
    log::MessageView view;
    uint64_t messages = 0, sum = 0;
    while (reader.next_message(view)) {
      ++messages;
      sum ^= bench::touch(view.data);
    }
    benchmark::DoNotOptimize(sum);
    if (messages != f.messages || reader.damage()) {
      state.SkipWithError("the reader did not return every message");
      break;
    }
  }
  set_read_counters(state, f);
}

void raw_read(benchmark::State& state, const BenchFile& f, bool touch) {
  auto block = std::make_unique_for_overwrite<std::byte[]>(kBlockBytes);
  for (auto _ : state) {
    auto source = core::open_file_source(f.path);
    uint64_t total = 0, sum = 0;
    for (size_t got; (got = source->read(block.get(), kBlockBytes)) > 0;) {
      total += got;
      if (touch) sum ^= bench::touch({block.get(), got});
    }
    benchmark::DoNotOptimize(sum);
    if (total != f.file_bytes) {
      state.SkipWithError("short read");
      break;
    }
  }
  set_read_counters(state, f);
}

void indexed_window(benchmark::State& state, const BenchFile& f) {
  const uint64_t mid = f.start_ns + (f.end_ns - f.start_ns) / 2,
                 half = static_cast<uint64_t>(kWindowS * 0.5e9);
  log::ReadFilter filter;
  filter.start_ns = mid - half;
  filter.end_ns = mid + half;
  uint64_t payload = 0, chunks = 0;
  for (auto _ : state) {
    auto source = core::open_file_source(f.path);
    auto reader = log::IndexedReader::open(*source);
    uint64_t sum = 0;
    payload = 0;
    const uint64_t n = reader->read_messages(filter, [&](const log::MessageView& m) {
      payload += m.data.size();
      sum ^= bench::touch(m.data);
    });
    benchmark::DoNotOptimize(sum);
    chunks = reader->chunks_decompressed();
    if (n != f.window_messages) {
      state.SkipWithError("the window did not return the messages streaming finds in it");
      break;
    }
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * payload));
  state.counters["messages"] = static_cast<double>(f.window_messages);
  state.counters["chunks"] = static_cast<double>(chunks);
}

// The records of one uncompressed stretch of mission, cut where the writer would cut its chunks.
std::vector<std::vector<std::byte>> chunk_sized_blocks(const bench::Mission& mission) {
  core::MemorySink sink;
  log::WriterOptions options;
  options.compression = log::Compression::kNone;
  bench::replay_mission(mission, sink, options, {});
  std::vector<std::vector<std::byte>> blocks;
  const auto& bytes = sink.bytes();
  for (size_t at = 0; at < bytes.size(); at += options.chunk_size) {
    size_t n = std::min<size_t>(options.chunk_size, bytes.size() - at);
    blocks.emplace_back(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                        bytes.begin() + static_cast<std::ptrdiff_t>(at + n));
  }
  return blocks;
}

void compress(benchmark::State& state, const bench::Mission& mission, log::Compression compression) {
  const auto blocks = chunk_sized_blocks(mission);
  uint64_t in_bytes = 0, out_bytes = 0;
  size_t bound = 0;
  for (const auto& b : blocks) {
    in_bytes += b.size();
    bound =
        std::max(bound, std::max(ZSTD_compressBound(b.size()), LZ4F_compressFrameBound(b.size(), nullptr)));
  }
  auto out = std::make_unique_for_overwrite<std::byte[]>(bound + 1024);
  ZSTD_CCtx* zstd = ZSTD_createCCtx();
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.blockSizeID = LZ4F_max4MB;
  for (auto _ : state) {
    out_bytes = 0;
    for (const auto& b : blocks) {
      size_t n = compression == log::Compression::kZstd
                     ? ZSTD_compressCCtx(zstd, out.get(), bound, b.data(), b.size(), 3)
                     : LZ4F_compressFrame(out.get(), bound + 1024, b.data(), b.size(), &prefs);
      out_bytes += n;
    }
    benchmark::DoNotOptimize(out.get());
  }
  ZSTD_freeCCtx(zstd);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * mission.payload_bytes));
  state.counters["realtime_x"] = benchmark::Counter(static_cast<double>(mission.period_ns) * 1e-9,
                                                    benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ratio"] = static_cast<double>(out_bytes) / static_cast<double>(in_bytes);
}

// The decompressor alone over the chunk-sized blocks compress() makes, into one reused buffer: the floor
// the compressed streamed reads stand on.
void decompress(benchmark::State& state, const bench::Mission& mission, log::Compression compression) {
  const auto blocks = chunk_sized_blocks(mission);
  std::vector<std::vector<std::byte>> packed;
  size_t largest = 0;
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.blockSizeID = LZ4F_max4MB;
  for (const auto& b : blocks) {
    largest = std::max(largest, b.size());
    std::vector<std::byte> p(
        std::max(ZSTD_compressBound(b.size()), LZ4F_compressFrameBound(b.size(), &prefs)));
    size_t n = compression == log::Compression::kZstd
                   ? ZSTD_compress(p.data(), p.size(), b.data(), b.size(), 3)
                   : LZ4F_compressFrame(p.data(), p.size(), b.data(), b.size(), &prefs);
    p.resize(n);
    packed.push_back(std::move(p));
  }
  std::vector<std::byte> out(largest);
  ZSTD_DCtx* zstd = ZSTD_createDCtx();
  LZ4F_dctx* lz4 = nullptr;
  LZ4F_createDecompressionContext(&lz4, LZ4F_VERSION);
  for (auto _ : state) {
    for (size_t i = 0; i < packed.size(); ++i) {
      size_t n = blocks[i].size();
      if (compression == log::Compression::kZstd) {
        n = ZSTD_decompressDCtx(zstd, out.data(), out.size(), packed[i].data(), packed[i].size());
      } else {
        size_t src = packed[i].size(), dst = out.size();
        LZ4F_resetDecompressionContext(lz4);
        LZ4F_decompress(lz4, out.data(), &dst, packed[i].data(), &src, nullptr);
        n = dst;
      }
      if (n != blocks[i].size()) {
        state.SkipWithError("decompression failed");
        break;
      }
    }
    benchmark::DoNotOptimize(out.data());
  }
  ZSTD_freeDCtx(zstd);
  LZ4F_freeDecompressionContext(lz4);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * mission.payload_bytes));
}

void write(benchmark::State& state, const bench::Mission& mission, log::Compression compression) {
  log::WriterOptions options;
  options.compression = compression;
  uint64_t file_bytes = 0;
  for (auto _ : state) {
    bench::NullSink sink;
    const bench::ReplayResult r = bench::replay_mission(mission, sink, options, {});
    file_bytes = r.file_bytes;
    benchmark::DoNotOptimize(file_bytes);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * mission.payload_bytes));
  state.counters["realtime_x"] = benchmark::Counter(static_cast<double>(mission.period_ns) * 1e-9,
                                                    benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ratio"] = static_cast<double>(file_bytes) / static_cast<double>(mission.payload_bytes);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  fs::path dir;
  bool temporary = false;
  std::map<log::Compression, BenchFile> files;
  std::unique_ptr<bench::Mission> mission;
  try {
    const bench::Flags flags = bench::parse_flags(argc, argv, {"dir", "duration-s"});
    if (!flags.positional.empty()) throw std::invalid_argument("unexpected argument " + flags.positional[0]);
    const double duration_s = flags.get_double("duration-s", 6000);
    if (flags.values.count("dir")) {
      dir = flags.get("dir", "");
    } else {
      dir = fs::temp_directory_path() / ("auvkit-log-bench-" + std::to_string(::getpid()));
      temporary = true;
    }
    fs::create_directories(dir);
    mission = std::make_unique<bench::Mission>(bench::capture_mission(kUniqueS));
    for (log::Compression c : kCompressions) {
      const std::string path = (dir / (bench::compression_label(c) + ".auv")).string();
      if (!fs::exists(path)) {
        std::fprintf(stderr, "log_bench: writing %s (%.0f s of mission)\n", path.c_str(), duration_s);
        log::WriterOptions options;
        options.compression = c;
        auto sink = core::open_file_sink(path);
        bench::ReplayLimit limit;
        limit.mission_s = duration_s;
        bench::replay_mission(*mission, *sink, options, limit);
        sink->commit();
      }
      files[c] = check_file(path);
      std::fprintf(stderr, "log_bench: %s: %llu messages, %.1f MB, checked\n", path.c_str(),
                   static_cast<unsigned long long>(files[c].messages),
                   static_cast<double>(files[c].file_bytes) / 1e6);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "log_bench: %s\n", e.what());
    return 1;
  }

  const bench::Mission& m = *mission;
  for (log::Compression c : kCompressions) {
    const std::string label = bench::compression_label(c);
    const BenchFile& f = files[c];
    benchmark::RegisterBenchmark(("Write/" + label).c_str(), [&m, c](benchmark::State& s) {
      write(s, m, c);
    })->Unit(benchmark::kMillisecond);
    if (c != log::Compression::kNone) {
      benchmark::RegisterBenchmark(("Compress/" + label).c_str(), [&m, c](benchmark::State& s) {
        compress(s, m, c);
      })->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("Decompress/" + label).c_str(), [&m, c](benchmark::State& s) {
        decompress(s, m, c);
      })->Unit(benchmark::kMillisecond);
    }
    benchmark::RegisterBenchmark(("StreamRead/" + label).c_str(), [&f](benchmark::State& s) {
      stream_read(s, f, true);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("StreamReadNoCrc/" + label).c_str(), [&f](benchmark::State& s) {
      stream_read(s, f, false);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("RawRead/" + label).c_str(), [&f](benchmark::State& s) {
      raw_read(s, f, false);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("RawReadTouch/" + label).c_str(), [&f](benchmark::State& s) {
      raw_read(s, f, true);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("IndexedWindow/" + label).c_str(), [&f](benchmark::State& s) {
      indexed_window(s, f);
    })->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (temporary) fs::remove_all(dir);
  return 0;
}
