# Parameterised knee templates: shapes, voxelisation, structured pre-meshes, parameter
# fitting (Ceres; ITK for distance maps, privately through voxmesh::itk).
file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(templates SOURCES ${SOURCES}
  PUBLIC_DEPS voxmesh::pipeline voxmesh::image voxmesh::mesh nlohmann_json::nlohmann_json
              Eigen3::Eigen
  PRIVATE_DEPS TBB::tbb voxmesh::itk Ceres::ceres)
if(VOXMESH_SANITIZE)
  # ITK 5.2's ScanlineFilterCommon::SetupLineOffsets (inside SignedMaurerDistanceMapImage
  # Filter's BinaryContourImageFilter) runs a ConstNeighborhoodIterator over a 2-D image
  # without a buffer, and SetPixelPointers offsets that null pointer: UBSan's
  # pointer-overflow check stops every distance map. The code is ITK's, instantiated in
  # this file only; the check stays on everywhere else.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/distance_map.cpp
                              PROPERTIES COMPILE_OPTIONS "-fno-sanitize=pointer-overflow")
endif()
