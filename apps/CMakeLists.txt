add_subdirectory(auvlog)
