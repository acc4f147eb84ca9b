# The Ceres mesh optimiser: untangling, shape improvement, nodes held on surfaces (fields
# from label images through ITK, privately).
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(optimize SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::mesh voxmesh::image voxmesh::core Eigen3::Eigen
  PRIVATE_DEPS voxmesh::quality TBB::tbb voxmesh::itk Ceres::ceres)
