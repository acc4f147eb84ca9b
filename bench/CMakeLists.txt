file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# naive_emitter.cpp (a reference to compare the voxmesh process with), perturb_mesh.cpp
# (a dev tool) and cgal_mesh3.cpp (the optional CGAL comparison below) are their own
# programs, not Google Benchmark sources.
list(REMOVE_ITEM SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/naive_emitter.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/perturb_mesh.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cgal_mesh3.cpp)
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

# CGAL Mesh_3 on a label image, written as a voxmesh Mesh: the comparison the README's
# measured-performance section quotes. Only with -DVOXMESH_BUILD_CGAL_BENCH=ON (needs
# libcgal-dev; CGAL 5.5 is header-only, GMP/MPFR/Boost come with it), so CI never compiles
# CGAL.
if(VOXMESH_BUILD_CGAL_BENCH)
  find_package(CGAL REQUIRED)
  add_executable(voxmesh_cgal_mesh3 cgal_mesh3.cpp)
  # voxmesh::itk: ITK for CGAL::Mesh_3::generate_label_weights (--weights-sigma).
  target_link_libraries(voxmesh_cgal_mesh3 PRIVATE voxmesh::io voxmesh::image voxmesh::quality
                        voxmesh::itk nlohmann_json::nlohmann_json CGAL::CGAL)
endif()
