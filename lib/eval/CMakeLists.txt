# Accuracy metrics for every auvkit product against ground truth (auv-eval): trajectories (ATE, RPE),
# detections (precision, recall, F1), tracks (OSPA, GOSPA, CLEAR MOT), depth grids (errors and uncertainty
# calibration), meshes (accuracy, completeness, Chamfer, F-score, Hausdorff, normals, watertightness),
# plan coverage of a structure (with exact ray casting), and the PLY / OBJ / STL readers.
# Plain C++ structs in, result types with brief() and to_json() out: no protobuf here (docs/metrics.md).
auvkit_add_module(eval KIND LIGHT
  SOURCES
    assignment.cpp
    coverage.cpp
    detection.cpp
    grid.cpp
    mesh.cpp
    mesh_io.cpp
    mesh_tree.cpp
    points.cpp
    report.cpp
    tracking.cpp
    trajectory.cpp
  DEPS Eigen3::Eigen auvkit::geo auvkit::core nlohmann_json::nlohmann_json)

# Adapters from .auv messages (protobuf) to the structs above, for auv-eval: a separate target so that the
# metrics build and link without protobuf.
auvkit_add_module(eval_proto KIND LIGHT
  SOURCES
    proto_adapters.cpp
  DEPS auvkit::eval auvkit::proto)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(eval_tests
    SOURCES
      fuzz/fuzz_mesh_io.cpp
      tests/assignment_test.cpp
      tests/coverage_test.cpp
      tests/detection_test.cpp
      tests/grid_test.cpp
      tests/mesh_io_fuzz_test.cpp
      tests/mesh_io_test.cpp
      tests/mesh_test.cpp
      tests/mesh_tree_test.cpp
      tests/ray_cast_test.cpp
      tests/report_test.cpp
      tests/test_meshes.cpp
      tests/tracking_test.cpp
      tests/trajectory_test.cpp
    DEPS auvkit::eval)
  auvkit_add_test(eval_proto_tests
    SOURCES
      tests/proto_adapters_test.cpp
    DEPS auvkit::eval_proto)
endif()
