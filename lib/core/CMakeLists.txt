voxmesh_module(core SOURCES src/status.cpp)
