cmake_minimum_required(VERSION 3.18)
project(voxmesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VOXMESH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(VOXMESH_BUILD_BENCH "Build the Google Benchmark targets" ON)
# bench/cgal_mesh3.cpp, a CGAL Mesh_3 comparison program (voxmesh_cgal_mesh3); needs
# libcgal-dev (CGAL 5.5, header-only) and VOXMESH_BUILD_BENCH. OFF, so CI never compiles CGAL.
option(VOXMESH_BUILD_CGAL_BENCH "Build the CGAL Mesh_3 comparison program in bench/" OFF)
if(VOXMESH_BUILD_CGAL_BENCH AND NOT VOXMESH_BUILD_BENCH)
  message(FATAL_ERROR "VOXMESH_BUILD_CGAL_BENCH=ON needs VOXMESH_BUILD_BENCH=ON (it lives in bench/)")
endif()
option(VOXMESH_WERROR "Treat warnings as errors" OFF)
option(VOXMESH_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
# Unity builds of the test executables and the CLI: their sources share heavy headers
# (GoogleTest, nlohmann/json, Eigen, CLI11, whose global validators are compiled in every
# translation unit), so compiling a few files as one saves most of the CI build. OFF
# compiles each file on its own (quicker rebuilds of one edited file).
option(VOXMESH_UNITY_BUILD "Compile tests and the CLI as unity batches" ON)

add_compile_options(-Wall -Wextra)
if(VOXMESH_WERROR)
  add_compile_options(-Werror)
endif()
if(VOXMESH_SANITIZE)
  # ASan + UBSan; every UBSan finding is fatal (no recovery), so a test that triggers
  # one fails. Leak suppressions for third-party code: tools/lsan.supp (tests/).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
  # Eigen trusts glibc's 16-byte malloc alignment except under ASan (__SANITIZE_ADDRESS__),
  # where it switches to its own aligned allocator that keeps the original pointer in
  # front of each block. Debian's Ceres is built without ASan, so an Eigen matrix Ceres
  # allocates and our code frees (ceres::GradientChecker::ProbeResults) was read before
  # its block: a heap-buffer-overflow in every gradient-check test. One allocator for
  # both sides; ASan's malloc is 16-byte aligned on x86-64 as glibc's is.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
# No include(${ITK_USE_FILE}): it would put ITK on every target. lib/itk hands ITK on to
# the modules that link voxmesh::itk only.
find_package(ZLIB REQUIRED)
# No ITKIONIFTI: NIfTI is read and written by Debian's nifticlib (NIFTI::nifti2), and
# ITK's bundled niftiio exports the same unprefixed symbols with another struct layout, so
# the two must never be linked into one program (the no_itk_niftiio test guards it).
# ITKDistanceMap: the signed Maurer distance maps templates fit parameters to and the
# optimiser's label surfaces come from (with ITKSmoothing's Gaussian, ITKAntiAlias).
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIOMeta
             ITKDistanceMap ITKSmoothing ITKAntiAlias ITKRegistrationMethodsv4 ITKOptimizersv4
             ITKMetricsv4 ITKTransform ITKSpatialObjects ITKImageGrid ITKImageFunction)
# Debian 12's NIFTIConfig.cmake (libnifti2-dev 3.0.1) points at /usr/lib/libznz.so.3.0.0,
# which the package installs under the multiarch directory: find_package(NIFTI CONFIG)
# stops the configuration with a fatal error (even QUIET). The library is imported here
# under the name that config file would give it.
if(NOT TARGET NIFTI::nifti2)
  find_path(NIFTI2_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
  find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
  find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
  add_library(NIFTI::nifti2 UNKNOWN IMPORTED)
  set_target_properties(NIFTI::nifti2 PROPERTIES
    IMPORTED_LOCATION ${NIFTI2_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${NIFTI2_INCLUDE_DIR}
    INTERFACE_LINK_LIBRARIES "${NIFTI_ZNZ_LIBRARY};ZLIB::ZLIB;m")
endif()
# Ceres: templates' parameter fitting (privately).
find_package(Ceres 2.1 REQUIRED CONFIG)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOLegacy IOImage)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VISTAIO REQUIRED IMPORTED_TARGET libvistaio)

include(cmake/voxmesh_module.cmake)

add_subdirectory(lib)
add_subdirectory(apps)

if(VOXMESH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED CONFIG)
  add_subdirectory(tests)
endif()
if(VOXMESH_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
  add_subdirectory(bench)
endif()
