add_subdirectory(auv-eval)
add_subdirectory(auvlog)
add_subdirectory(sonar-decode)
