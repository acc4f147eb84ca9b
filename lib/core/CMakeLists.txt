voxmesh_module(core SOURCES src/status.cpp src/system.cpp)
