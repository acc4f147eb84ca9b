voxmesh_module(mesh
  SOURCES src/cell_type.cpp src/mesh.cpp
  PUBLIC_DEPS voxmesh::core)
