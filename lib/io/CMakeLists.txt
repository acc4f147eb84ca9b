# io is the only module (with fit, later) that sees ITK (through voxmesh::itk), VTK,
# nifticlib and libvistaio; all private, so its consumers only link them.
file(GLOB VOXMESH_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(io
  SOURCES ${VOXMESH_IO_SOURCES}
  PUBLIC_DEPS voxmesh::image voxmesh::mesh
  PRIVATE_DEPS voxmesh::itk VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOLegacy
               VTK::IOImage PkgConfig::VISTAIO NIFTI::nifti2 ZLIB::ZLIB nlohmann_json::nlohmann_json)
vtk_module_autoinit(TARGETS voxmesh_io MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOLegacy
                    VTK::IOImage)
