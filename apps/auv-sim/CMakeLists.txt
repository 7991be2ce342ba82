auvkit_add_tool(auv-sim SOURCES main.cpp DEPS auvkit::tools_sim)
