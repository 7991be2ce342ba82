if(TARGET auvkit::tools_slam)
  auvkit_add_tool(slam-batch SOURCES main.cpp DEPS auvkit::tools_slam)
endif()
