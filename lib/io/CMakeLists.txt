# io is the only module (with fit, later) that sees ITK, VTK and libvistaio.
file(GLOB VOXMESH_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxmesh_module(io
  SOURCES ${VOXMESH_IO_SOURCES}
  PUBLIC_DEPS voxmesh::image voxmesh::mesh
  PRIVATE_DEPS ${ITK_LIBRARIES} VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOLegacy
               PkgConfig::VISTAIO ZLIB::ZLIB)
target_include_directories(voxmesh_io PRIVATE ${ITK_INCLUDE_DIRS})
vtk_module_autoinit(TARGETS voxmesh_io MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOLegacy)
