auvkit_add_tool(auv-eval SOURCES main.cpp DEPS auvkit::tools)
