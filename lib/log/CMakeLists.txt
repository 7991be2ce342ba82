# module log: the .auv (MCAP) container, written from the specification.
auvkit_add_module(log KIND LIGHT
  SOURCES
    compression.cpp
    crc32.cpp
    indexed_reader.cpp
    records.cpp
    recover.cpp
    stream_reader.cpp
    wire.cpp
    writer.cpp
  DEPS auvkit::core
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(log_tests
    SOURCES
      fuzz/fuzz_stream_reader.cpp
      tests/compression_test.cpp
      tests/conformance_test.cpp
      tests/crc32_test.cpp
      tests/damage_test.cpp
      tests/fuzz_corpus_test.cpp
      tests/indexed_reader_test.cpp
      tests/memory_test.cpp
      tests/round_trip_test.cpp
      tests/test_util.cpp
    DEPS auvkit::log nlohmann_json::nlohmann_json PkgConfig::LZ4)
endif()
