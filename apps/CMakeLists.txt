add_subdirectory(auvlog)
add_subdirectory(sonar-decode)
