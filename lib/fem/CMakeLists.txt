# Finite elements for -div(sigma grad u) = f: elements, assembly, preconditioned CG,
# source models, and the analytic multi-layer sphere references `validate sphere` runs.
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(fem SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::mesh voxmesh::core Eigen3::Eigen PRIVATE_DEPS TBB::tbb)
