add_subdirectory(auv-eval)
add_subdirectory(auv-sim)
add_subdirectory(auvlog)
add_subdirectory(sonar-decode)
