// A realistic synthetic .auv for tests and benchmarks, until auv-sim writes whole missions: side-scan
// pings (port + starboard, 16-bit Rayleigh speckle over a range-dependent seabed return, a nadir gap),
// depth and GNSS-style fixes, mission metadata and a mounting. Deterministic from the seed.
#pragma once

#include <cstdint>

#include "core/io.h"
#include "log/writer.h"

namespace auvkit::testing {

struct SampleLogOptions {
  double duration_s = 60.0;
  double ping_rate_hz = 10.0;
  uint32_t samples_per_channel = 4096;
  double depth_rate_hz = 5.0;
  double fix_rate_hz = 1.0;
  uint64_t start_ns = 1653941638000000000ull;  // 2022-05-30T20:13:58Z
  uint32_t seed = 1;
  log::WriterOptions writer;
};

struct SampleLogCounts {
  uint64_t pings = 0;
  uint64_t depths = 0;
  uint64_t fixes = 0;
  uint64_t messages() const { return pings + depths + fixes; }
};

// Writes the whole file (and closes the writer). Topics: /sonar/sss/port_stbd (auvkit.SidescanPing),
// /nav/depth (auvkit.Depth), /nav/fix (auvkit.PositionFix).
SampleLogCounts write_sample_log(core::ByteSink& sink, const SampleLogOptions& options);

}  // namespace auvkit::testing
