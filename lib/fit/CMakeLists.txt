# Template fitting: registration (ITK, privately) of template pre-meshes onto patient
# segmentations, node mapping with the connectivity kept, repair with the optimiser,
# whole-knee assembly and scoring.
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(fit SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::templates voxmesh::optimize voxmesh::mesh voxmesh::image voxmesh::core
              nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE_DEPS voxmesh::quality voxmesh::validate TBB::tbb voxmesh::itk Ceres::ceres)
# Not in the sanitiser build's default targets (no suite there uses it; tests/CMakeLists.txt).
if(VOXMESH_SANITIZE)
  set_target_properties(voxmesh_fit PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
