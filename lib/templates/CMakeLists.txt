# Parameterised knee templates: shapes, voxelisation, structured pre-meshes, parameter
# fitting (Ceres; ITK for distance maps, privately through voxmesh::itk/distance_map.h).
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(templates SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::pipeline voxmesh::image voxmesh::mesh nlohmann_json::nlohmann_json
              Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb voxmesh::itk Ceres::ceres)
# Not in the sanitiser build's default targets (no suite there uses it; tests/CMakeLists.txt).
if(VOXMESH_SANITIZE)
  set_target_properties(voxmesh_templates PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
