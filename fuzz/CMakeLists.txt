# libFuzzer targets, one per decoder. The harnesses live beside their module (lib/<module>/fuzz/).
auvkit_add_fuzzer(fuzz_mcap SOURCES ${PROJECT_SOURCE_DIR}/lib/log/fuzz/fuzz_stream_reader.cpp DEPS auvkit::log)
auvkit_add_fuzzer(fuzz_decode SOURCES ${PROJECT_SOURCE_DIR}/lib/decode/fuzz/fuzz_decoders.cpp DEPS auvkit::decode)
auvkit_add_fuzzer(fuzz_mesh_io SOURCES ${PROJECT_SOURCE_DIR}/lib/eval/fuzz/fuzz_mesh_io.cpp DEPS auvkit::eval)
