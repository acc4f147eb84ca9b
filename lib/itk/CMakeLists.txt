# The private ITK bridge. voxmesh_itk carries ITK's libraries, include directories and
# definitions as its PUBLIC usage requirements, so exactly the modules that link it
# (privately: io, fit) compile against ITK; their own consumers only link.
voxmesh_module(itk
  SOURCES src/bridge.cpp src/distance_map.cpp src/exception.cpp
  PUBLIC_DEPS voxmesh::image ${ITK_LIBRARIES})
if(VOXMESH_SANITIZE)
  # ITK 5.2's ScanlineFilterCommon::SetupLineOffsets (inside SignedMaurerDistanceMapImage
  # Filter's BinaryContourImageFilter) runs a ConstNeighborhoodIterator over a 2-D image
  # without a buffer, and SetPixelPointers offsets that null pointer: UBSan's
  # pointer-overflow check stops every distance map. The code is ITK's, instantiated in
  # this file only; the check stays on everywhere else.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/distance_map.cpp
                              PROPERTIES COMPILE_OPTIONS "-fno-sanitize=pointer-overflow")
endif()
target_include_directories(voxmesh_itk SYSTEM PUBLIC ${ITK_INCLUDE_DIRS})
# One Eigen per translation unit: see the comment in voxmesh/itk/bridge.h.
target_compile_definitions(voxmesh_itk PUBLIC ITK_USE_SYSTEM_EIGEN)

# itkImageFileReader.h and itkImageFileWriter.h register ITK's image IO factories
# (NIfTI, NRRD, MetaImage: the components found in the top-level CMakeLists.txt) through
# a header that UseITK.cmake (ITK_USE_FILE) generates, when ITK_IO_FACTORY_REGISTER_MANAGER
# is defined. UseITK also adds ITK's include directories and that definition to every
# target of the directory that includes it: here that is voxmesh_itk alone, and the
# generated header and the definition are handed on to the modules that link it.
include(${ITK_USE_FILE})
target_include_directories(voxmesh_itk PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/ITKFactoryRegistration)
target_compile_definitions(voxmesh_itk PUBLIC ITK_IO_FACTORY_REGISTER_MANAGER)
