auvkit_add_module(core KIND LIGHT
  SOURCES
    cli.cpp
    error.cpp
    io.cpp
    options.cpp
    progress.cpp
    sha256.cpp
    statistics.cpp
    summary.cpp
    time.cpp
  DEPS nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(auvkit_core PRIVATE AUVKIT_VERSION="${PROJECT_VERSION}")

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(core_tests
    SOURCES
      tests/io_test.cpp
      tests/options_test.cpp
      tests/statistics_test.cpp
      tests/time_test.cpp
    DEPS auvkit::core)
endif()
