file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(validate SOURCES ${SOURCES} PUBLIC_DEPS voxmesh::quality voxmesh::image voxmesh::mesh TBB::tbb)
