file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# naive_emitter.cpp is its own program (a reference to compare the voxmesh process with),
# not a Google Benchmark source.
list(REMOVE_ITEM SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/naive_emitter.cpp)
if(SOURCES)
  add_executable(voxmesh_bench ${SOURCES})
  target_link_libraries(voxmesh_bench PRIVATE voxmesh::io voxmesh::pipeline voxmesh::optimize
                        voxmesh::validate benchmark::benchmark TBB::tbb)
endif()

# A deliberately naive, single-purpose 5-tets-per-voxel emitter with its own VTU writer:
# the yardstick for the whole `voxmesh mesh ... --element tet5` process
# (tools/bench-vs-naive runs both side by side).
add_executable(voxmesh_naive_emitter naive_emitter.cpp)
target_link_libraries(voxmesh_naive_emitter PRIVATE voxmesh::io voxmesh::image)
