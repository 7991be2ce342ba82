# (module sim_vehicle: see ../CMakeLists.txt)
