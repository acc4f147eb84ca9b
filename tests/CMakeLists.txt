include(GoogleTest)

# Synthetic label images shared by all suites.
add_library(voxmesh_testutil STATIC util/synthetic.cpp util/process.cpp)
target_include_directories(voxmesh_testutil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxmesh_testutil PUBLIC voxmesh::image)
target_compile_definitions(voxmesh_testutil PUBLIC
  VOXMESH_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data/real"
  VOXMESH_MESHCHECK="${CMAKE_SOURCE_DIR}/../shared/tools/meshcheck"
  VOXMESH_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
  VOXMESH_CLI="$<TARGET_FILE:voxmesh>")

# One GoogleTest executable per module: tests/<module>/*.cpp -> test_<module>.
function(voxmesh_test module)
  file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT SOURCES)
    return()
  endif()
  add_executable(test_${module} ${SOURCES})
  target_link_libraries(test_${module} PRIVATE ${ARGN} voxmesh_testutil GTest::gtest_main)
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

voxmesh_test(core voxmesh::core)
voxmesh_test(image voxmesh::image)
voxmesh_test(itk voxmesh::itk)
voxmesh_test(mesh voxmesh::mesh TBB::tbb)
voxmesh_test(voxel voxmesh::pipeline voxmesh::validate)
voxmesh_test(boundary voxmesh::pipeline voxmesh::validate)
voxmesh_test(quality voxmesh::quality)
voxmesh_test(order voxmesh::order)
voxmesh_test(validate voxmesh::validate voxmesh::pipeline)
voxmesh_test(pipeline voxmesh::pipeline voxmesh::validate)
voxmesh_test(io voxmesh::io voxmesh::pipeline voxmesh::validate PkgConfig::VISTAIO)
voxmesh_test(cli voxmesh::io voxmesh::validate)
voxmesh_test(real voxmesh::io voxmesh::pipeline voxmesh::validate)
if(TARGET test_cli)
  add_dependencies(test_cli voxmesh)
endif()

# The checked-in .clang-format is the style; the suite fails when a source drifts.
find_program(CLANG_FORMAT_EXE NAMES clang-format clang-format-14)
if(CLANG_FORMAT_EXE)
  file(GLOB_RECURSE VOXMESH_FORMATTED_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_SOURCE_DIR}/lib/*.h ${CMAKE_SOURCE_DIR}/lib/*.cpp ${CMAKE_SOURCE_DIR}/apps/*.h
       ${CMAKE_SOURCE_DIR}/apps/*.cpp ${CMAKE_SOURCE_DIR}/tests/*.h ${CMAKE_SOURCE_DIR}/tests/*.cpp
       ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  add_test(NAME format_check COMMAND ${CLANG_FORMAT_EXE} --dry-run --Werror ${VOXMESH_FORMATTED_SOURCES})
endif()
