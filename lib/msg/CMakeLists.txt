# Messages of the .auv format: typed protobuf writing over MCAP, schema-driven decoding (JSON, flat
# fields for CSV), the file's metadata records, and the catalog of schemas and topic conventions.
auvkit_add_module(msg KIND LIGHT
  SOURCES
    catalog.cpp
    descriptor_set.cpp
    dynamic_decoder.cpp
    metadata.cpp
    proto_io.cpp
    samples.cpp
  DEPS auvkit::proto auvkit::log auvkit::core)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(msg_tests
    SOURCES
      tests/descriptor_set_test.cpp
      tests/dynamic_decoder_test.cpp
      tests/fill.cpp
      tests/metadata_test.cpp
      tests/node_reader_test.cpp
      tests/samples_test.cpp
    DEPS auvkit::msg)
endif()
