auvkit_add_tool(sonar-decode SOURCES main.cpp DEPS auvkit::tools)
