auvkit_add_tool(auvlog SOURCES main.cpp DEPS auvkit::tools)
