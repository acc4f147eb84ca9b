voxmesh_module(mesh
  SOURCES src/attribute.cpp src/mesh.cpp src/operations.cpp src/separate.cpp src/surface.cpp src/topology.cpp
  PUBLIC_DEPS voxmesh::core PRIVATE_DEPS TBB::tbb)
