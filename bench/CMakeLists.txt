file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(SOURCES)
  add_executable(voxmesh_bench ${SOURCES})
  target_link_libraries(voxmesh_bench PRIVATE voxmesh::io voxmesh::pipeline
                        voxmesh::validate benchmark::benchmark TBB::tbb)
endif()
