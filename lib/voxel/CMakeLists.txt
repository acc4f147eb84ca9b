file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(voxel SOURCES ${SOURCES} PUBLIC_DEPS voxmesh::image voxmesh::mesh TBB::tbb)
