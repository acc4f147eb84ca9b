# Finite elements for -div(sigma grad u) = f: elements, assembly, preconditioned CG,
# source models, and the analytic multi-layer sphere references `validate sphere` runs.
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# OpenMP only for Eigen: its sparse matrix x vector product (the CG's main cost on a
# row-major matrix used as Lower|Upper) runs on all cores under OpenMP, not otherwise.
find_package(OpenMP COMPONENTS CXX)
set(FEM_PRIVATE_DEPS TBB::tbb)
if(OpenMP_CXX_FOUND)
  list(APPEND FEM_PRIVATE_DEPS OpenMP::OpenMP_CXX)
endif()
voxmesh_module(fem SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::mesh voxmesh::core Eigen3::Eigen PRIVATE_DEPS ${FEM_PRIVATE_DEPS})
