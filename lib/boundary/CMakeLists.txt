file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(boundary SOURCES ${SOURCES} PUBLIC_DEPS voxmesh::voxel voxmesh::mesh PRIVATE_DEPS voxmesh::quality TBB::tbb)
