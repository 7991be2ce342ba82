# message schemas: see proto/CMakeLists.txt (written by the messages work)
