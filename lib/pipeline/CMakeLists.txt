# The end-to-end generators (image -> mesh), composed from the modules below.
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(pipeline SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::voxel voxmesh::boundary voxmesh::quality voxmesh::order voxmesh::optimize
              voxmesh::fem TBB::tbb
  PRIVATE_DEPS voxmesh::validate)
