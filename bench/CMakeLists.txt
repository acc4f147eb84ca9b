file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# naive_emitter.cpp (a reference to compare the voxmesh process with) and perturb_mesh.cpp
# (a dev tool) are their own programs, not Google Benchmark sources.
list(REMOVE_ITEM SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/naive_emitter.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/perturb_mesh.cpp)
if(SOURCES)
  add_executable(voxmesh_bench ${SOURCES})
  target_link_libraries(voxmesh_bench PRIVATE voxmesh::io voxmesh::pipeline voxmesh::optimize
                        voxmesh::validate voxmesh::fem benchmark::benchmark TBB::tbb)
endif()

# A deliberately naive, single-purpose 5-tets-per-voxel emitter with its own VTU writer:
# the yardstick for the whole `voxmesh mesh ... --element tet5` process
# (tools/bench-vs-naive runs both side by side).
add_executable(voxmesh_naive_emitter naive_emitter.cpp)
target_link_libraries(voxmesh_naive_emitter PRIVATE voxmesh::io voxmesh::image)

# Tangles a mesh file (interior nodes displaced at random) for the optimiser's acceptance
# runs: bench/improve_acceptance.sh chains phantom -> mesh -> this -> improve -> meshcheck.
add_executable(voxmesh_perturb_mesh perturb_mesh.cpp)
target_link_libraries(voxmesh_perturb_mesh PRIVATE voxmesh::io voxmesh::validate)
