file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(order SOURCES ${SOURCES} PUBLIC_DEPS voxmesh::mesh TBB::tbb)
