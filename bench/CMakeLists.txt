# Benchmarks of the .auv (MCAP) format: scripts/bench.sh builds, runs and tabulates them (`make bench`);
# docs/benchmarks.md has the commands and the results.
add_library(auvkit_bench_data STATIC bench_data.cpp)
target_include_directories(auvkit_bench_data PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvkit_bench_data PUBLIC auvkit::log auvkit::sample_log)
target_compile_options(auvkit_bench_data PRIVATE -Wall -Wextra)

# Google Benchmark microbenchmarks: write, compress, streamed/raw/indexed read per compression.
add_executable(log_bench log_bench.cpp)
target_link_libraries(log_bench PRIVATE auvkit_bench_data benchmark::benchmark PkgConfig::ZSTD PkgConfig::LZ4)

# Writes a benchmark file of a given mission length or size.
add_executable(make_log make_log.cpp)
target_link_libraries(make_log PRIVATE auvkit_bench_data)

# Streams (or reads a window of) a file and prints messages, bytes, seconds and memory: timed beside
# `cat` and @mcap/core, and run over 100 MB to 10 GB files to show that memory stays flat.
add_executable(read_log read_log.cpp)
target_link_libraries(read_log PRIVATE auvkit_bench_data)

# auv-sim's ray casting: the Embree caster beside auvkit's own BVH (eval::MeshTree) over the seabed of
# bench/scenarios/lawnmower_1h.json; scripts/bench_sim.sh runs it with the 1-hour simulation.
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE auvkit::sim_embree auvkit::sim_worldgen auvkit::eval benchmark::benchmark)

# sonar-decode's decoders over a real file repeated to 1 GB, beside reading the same bytes
# (scripts/bench_decode.sh).
add_executable(decode_bench decode_bench.cpp)
target_link_libraries(decode_bench PRIVATE auvkit_bench_data auvkit::decode)

foreach(target log_bench make_log read_log sim_bench decode_bench)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()

# The side-scan thresholding detector (2 x 4096 samples a ping), its median beside OpenCV's medianBlur, and
# the registration features on a 256 x 700 polar frame (docs/detect/sidescan.md).
add_executable(detect_sss_bench detect_sss_bench.cpp)
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d calib3d)
target_link_libraries(detect_sss_bench PRIVATE auvkit::detect opencv_imgproc benchmark::benchmark)
target_compile_options(detect_sss_bench PRIVATE -Wall -Wextra)
set_target_properties(detect_sss_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# The tracker's update() with 20 tracks and 30 detections a frame, GNN and JPDA (docs/track.md).
add_executable(track_bench track_bench.cpp)
target_link_libraries(track_bench PRIVATE auvkit::track benchmark::benchmark)
target_compile_options(track_bench PRIVATE -Wall -Wextra)
set_target_properties(track_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# The Haar cascade detector with the shipped side-scan model over a 1000 x 1000 waterfall
# (docs/detect/cascade.md).
add_executable(detect_cascade_bench detect_cascade_bench.cpp)
target_link_libraries(detect_cascade_bench PRIVATE auvkit::detect benchmark::benchmark)
target_compile_definitions(detect_cascade_bench PRIVATE AUVKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(detect_cascade_bench PRIVATE -Wall -Wextra)
set_target_properties(detect_cascade_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# The forward-looking sonar detector and its data selection on a 256-beam x 700-range frame
# (docs/detect/fls.md).
add_executable(detect_fls_bench detect_fls_bench.cpp)
target_link_libraries(detect_fls_bench PRIVATE auvkit::detect benchmark::benchmark)
target_compile_options(detect_fls_bench PRIVATE -Wall -Wextra)
set_target_properties(detect_fls_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# The MAUV region quadtree against a dense array: memory on sparse and dense maps (1024^2, 4096^2) and
# 256 x 256 window extraction / write-back (docs/world/quadtree.md).
if(TARGET auvkit::world)
  add_executable(world_quadtree_bench world_quadtree_bench.cpp)
  target_link_libraries(world_quadtree_bench PRIVATE auvkit::world benchmark::benchmark)
  target_compile_options(world_quadtree_bench PRIVATE -Wall -Wextra)
  set_target_properties(world_quadtree_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# Side-scan mosaicking: pings/s of 2 x 2000 samples into a 0.25 m grid (docs/mosaic.md).
if(TARGET auvkit::mosaic)
  add_executable(mosaic_bench mosaic_bench.cpp)
  target_link_libraries(mosaic_bench PRIVATE auvkit::mosaic benchmark::benchmark)
  target_compile_options(mosaic_bench PRIVATE -Wall -Wextra)
  set_target_properties(mosaic_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# Bathymetric gridding throughput, CUBE and binned, at 1e6 soundings (docs/bathy.md); grid_xyz is the
# tiny XYZ gridder that scripts/bench_gridding.sh runs beside gdal_grid.
if(TARGET auvkit::bathy)
  add_executable(bathy_bench bathy_bench.cpp)
  target_link_libraries(bathy_bench PRIVATE auvkit::bathy benchmark::benchmark)
  add_executable(grid_xyz grid_xyz.cpp)
  target_link_libraries(grid_xyz PRIVATE auvkit::bathy)
  foreach(target bathy_bench grid_xyz)
    target_compile_options(${target} PRIVATE -Wall -Wextra)
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  endforeach()
endif()

# Local array maps: re-centring 256 x 256 and 512 x 512 windows on ArrayMapStore, and propagating a
# 10 x 10 dirty block up the mission / vehicle / E-move hierarchy (docs/world/local_maps.md).
if(TARGET auvkit::world)
  add_executable(world_localmap_bench world_localmap_bench.cpp)
  target_link_libraries(world_localmap_bench PRIVATE auvkit::world benchmark::benchmark)
  target_compile_options(world_localmap_bench PRIVATE -Wall -Wextra)
  set_target_properties(world_localmap_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# Confidence-based sensor updates of the E-move map: per depth-sonar and per forward-sonar reading at 10, 50
# and 100 m with 0.5 m cells, and the pre-filter (docs/world/updates.md).
if(TARGET auvkit::world)
  add_executable(world_update_bench world_update_bench.cpp)
  target_link_libraries(world_update_bench PRIVATE auvkit::world benchmark::benchmark)
  target_compile_options(world_update_bench PRIVATE -Wall -Wextra)
  set_target_properties(world_update_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# The world model's PR / PMR quadtrees, A* on 256^2 and 1024^2 E-move maps and path traversability
# (docs/world/objects.md, docs/world/traversability.md).
if(TARGET auvkit::world)
  add_executable(world_objects_bench world_objects_bench.cpp)
  target_link_libraries(world_objects_bench PRIVATE auvkit::world benchmark::benchmark)
  target_compile_options(world_objects_bench PRIVATE -Wall -Wextra)
  set_target_properties(world_objects_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# Raster products of a 1000 x 1000 grid: GeoTIFF/COG/netCDF/BAG writes, hillshade quicklook, reprojection
# (docs/export/rasters.md).
if(TARGET auvkit::export)
  add_executable(export_raster_bench export_raster_bench.cpp)
  target_link_libraries(export_raster_bench PRIVATE auvkit::export benchmark::benchmark)
  target_compile_options(export_raster_bench PRIVATE -Wall -Wextra)
  set_target_properties(export_raster_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# Point-cloud (LAS 1.4, PLY, PCD; 1 M soundings) and vector (KML, CSV) writers (docs/export/points.md).
if(TARGET auvkit::export)
  add_executable(export_points_bench export_points_bench.cpp)
  target_link_libraries(export_points_bench PRIVATE auvkit::export benchmark::benchmark)
  target_compile_options(export_points_bench PRIVATE -Wall -Wextra)
  set_target_properties(export_points_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()

# Two-view camera registration beside OpenCV's SIFT + findEssentialMat + recoverPose on the rendered plane
# of lib/vision/tests/rendered_plane.h: time and accuracy against the known poses (docs/slam/camera.md).
if(TARGET auvkit_vision_rendered_plane)
  add_executable(vision_bench vision_bench.cpp)
  target_link_libraries(vision_bench PRIVATE auvkit_vision_rendered_plane opencv_features2d opencv_calib3d
                                             benchmark::benchmark)
  target_compile_options(vision_bench PRIVATE -Wall -Wextra)
  set_target_properties(vision_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()
