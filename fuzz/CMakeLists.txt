# libFuzzer targets, one per decoder. The harnesses live beside their module (lib/<module>/fuzz/).
auvkit_add_fuzzer(fuzz_mcap SOURCES ${PROJECT_SOURCE_DIR}/lib/log/fuzz/fuzz_stream_reader.cpp DEPS auvkit::log)
