# (module sim_worldgen: see ../CMakeLists.txt)
