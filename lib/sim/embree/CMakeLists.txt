# (module sim_embree: see ../CMakeLists.txt)
