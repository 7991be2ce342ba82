# One run_<tool>() per tool, with its option table; apps/<tool>/main.cpp only calls it.
# Quicklook PNGs (tools/snapshot.cpp) through libpng.
find_package(PNG REQUIRED)
auvkit_add_module(tools KIND LIGHT
  SOURCES
    auv_eval.cpp
    auvlog.cpp
    cascade_training.cpp
    detect.cpp
    detect_options.cpp
    geojson_export.cpp
    log_io.cpp
    log_reader.cpp
    nav_feed.cpp
    option_binder.cpp
    sample_arrays.cpp
    snapshot.cpp
    sonar_decode.cpp
    sss_mosaic.cpp
    stage.cpp
    track.cpp
    track_options.cpp
    world_stage.cpp
  DEPS auvkit::decode auvkit::detect auvkit::track auvkit::world auvkit::eval_proto auvkit::georef auvkit::mosaic auvkit::msg
       auvkit::log auvkit::core
  PRIVATE_DEPS PNG::PNG)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(tools_tests
    SOURCES
      tests/auv_eval_test.cpp
      tests/auvlog_cli_test.cpp
      tests/detect_cli_test.cpp
      tests/stage_test.cpp
    DEPS auvkit::tools auvkit::sample_log nlohmann_json::nlohmann_json)
  # The CLI tests run the built tools.
  add_dependencies(tools_tests auv-eval auvlog sonar-decode detect track)
endif()

if(AUVKIT_BUILD_TESTS)
  # detect and track end to end on auv-sim missions, scored by auv-eval (docs/detect/results.md).
  auvkit_add_test(detect_sim_tests
    SOURCES
      tests/detect_sim_test.cpp
    DEPS auvkit::msg auvkit::log auvkit::proto nlohmann_json::nlohmann_json)
  add_dependencies(detect_sim_tests auv-sim detect track auv-eval)
endif()

# auv-sim links the Embree ray caster: a heavy module of its own, so that the light tools stay light.
auvkit_add_module(tools_sim KIND HEAVY
  SOURCES
    auv_sim.cpp
  DEPS auvkit::tools auvkit::sim_run)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(tools_sim_tests
    SOURCES
      tests/auv_sim_test.cpp
    DEPS auvkit::msg auvkit::log auvkit::proto Eigen3::Eigen nlohmann_json::nlohmann_json)
  add_dependencies(tools_sim_tests auv-sim sonar-decode)
endif()

if(AUVKIT_BUILD_TESTS)
  # The side-scan mosaic (run_sss_mosaic) end to end on an auv-sim survey and the real Scotsman XTF.
  auvkit_add_test(mosaic_sim_tests
    SOURCES
      tests/sss_mosaic_test.cpp
    DEPS auvkit::tools auvkit::msg auvkit::log auvkit::proto Eigen3::Eigen)
  add_dependencies(mosaic_sim_tests auv-sim sonar-decode)
endif()

# slam-batch drives the Ceres back end (lib/slam): a heavy module of its own.
if(TARGET auvkit::slam)
  auvkit_add_module(tools_slam KIND HEAVY
    SOURCES frontend_scan.cpp graph_message.cpp mission_frontends.cpp mission_inputs.cpp mission_sonar.cpp
            slam_batch.cpp
    DEPS auvkit::tools auvkit::msg auvkit::log auvkit::proto auvkit::geo auvkit::core auvkit::posegraph
         auvkit::slam auvkit::vision auvkit::frontend)
endif()

# map-export and the exporters it drives link GDAL (lib/export): a heavy module of its own, so that the
# light tools stay light. Each part lists its own sources.
set(TOOLS_MAP_LEAD_SOURCES
  map_export.cpp
  map_outputs.cpp
  soundings.cpp)
set(TOOLS_MAP_VECTOR_SOURCES vector_export.cpp)
set(TOOLS_MAP_SOURCES ${TOOLS_MAP_LEAD_SOURCES} ${TOOLS_MAP_VECTOR_SOURCES})
if(TOOLS_MAP_SOURCES AND TARGET auvkit::export AND TARGET auvkit::bathy)
  auvkit_add_module(tools_map KIND HEAVY
    SOURCES ${TOOLS_MAP_SOURCES}
    DEPS auvkit::tools auvkit::export auvkit::bathy)
endif()
if(AUVKIT_BUILD_TESTS AND TARGET auvkit::tools_map)
  # KML / CSV / GeoJSON from an auv-sim run, against the log's truth and plan (docs/export/vectors.md).
  auvkit_add_test(vector_export_tests
    SOURCES
      tests/vector_export_test.cpp
    DEPS auvkit::tools_map auvkit::msg auvkit::log auvkit::proto Eigen3::Eigen nlohmann_json::nlohmann_json)
  add_dependencies(vector_export_tests auv-sim detect)
endif()
if(AUVKIT_BUILD_TESTS AND TARGET auvkit::tools_map)
  # map-export end to end: real multibeam files against independently binned soundings (GDAL, GMT read
  # the products), auv-sim's multibeam survey scored by auv-eval, the world model on a simulated transit.
  auvkit_add_test(map_export_tests
    SOURCES
      tests/map_export_test.cpp
    DEPS auvkit::eval_proto auvkit::msg auvkit::log auvkit::proto ${GeographicLib_LIBRARIES}
         nlohmann_json::nlohmann_json)
  add_dependencies(map_export_tests map-export sonar-decode auv-sim auv-eval detect track)
endif()

if(AUVKIT_BUILD_TESTS AND TARGET auvkit::tools_slam)
  # slam-batch end to end on the shared benchmark graphs: SE-Sync's published optimum, the files' own
  # contents and the posegraph readers reading back what the tool wrote (docs/tools/slam-batch.md).
  auvkit_add_test(slam_batch_tests SOURCES tests/slam_batch_test.cpp DEPS auvkit::posegraph nlohmann_json::nlohmann_json)
  add_dependencies(slam_batch_tests slam-batch)
endif()

if(AUVKIT_BUILD_TESTS AND TARGET auvkit::tools_slam)
  # The pose graph of an auv-sim mission's navigation (DVL, AHRS, depth, USBL), solved and scored against
  # /truth/pose; build_mission_graph on exact synthetic inputs (docs/slam/missions.md).
  auvkit_add_test(mission_graph_tests SOURCES tests/mission_graph_test.cpp
    DEPS auvkit::tools_slam auvkit::eval auvkit::slam auvkit::posegraph auvkit::submap auvkit::msg auvkit::log auvkit::proto
         nlohmann_json::nlohmann_json)
  add_dependencies(mission_graph_tests auv-sim slam-batch auv-eval auvlog detect)
  # Camera loop closures on the simulated hull inspection, scored against /truth/pose.
  auvkit_add_test(mission_frontends_tests SOURCES tests/mission_frontends_test.cpp
    DEPS auvkit::tools_slam auvkit::eval auvkit::slam auvkit::posegraph auvkit::proto nlohmann_json::nlohmann_json)
  add_dependencies(mission_frontends_tests auv-sim)
  # Sonar (NDT) loop closures on a simulated FLS loop over a rocky seabed, scored against /truth/pose.
  auvkit_add_test(mission_sonar_tests SOURCES tests/mission_sonar_test.cpp
    DEPS auvkit::tools_slam auvkit::eval auvkit::slam auvkit::posegraph auvkit::proto nlohmann_json::nlohmann_json)
  add_dependencies(mission_sonar_tests auv-sim slam-batch)
endif()
