file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxmesh/*.cpp)
add_executable(voxmesh ${SOURCES})
# The sanitiser build has no CLI suite (tests/CMakeLists.txt): the executable is built only
# on request there (cmake --build build-asan --target voxmesh).
if(VOXMESH_SANITIZE)
  set_target_properties(voxmesh PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
if(VOXMESH_UNITY_BUILD)
  set_target_properties(voxmesh PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
endif()
target_link_libraries(voxmesh PRIVATE voxmesh::io voxmesh::pipeline voxmesh::quality
                      voxmesh::order voxmesh::validate voxmesh::templates voxmesh::optimize voxmesh::fit CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
# `voxmesh --version` reports the project() version.
target_compile_definitions(voxmesh PRIVATE VOXMESH_VERSION="${PROJECT_VERSION}")
# `voxmesh phantom knee` reads the default knee templates from the source tree unless
# --templates says otherwise.
target_compile_definitions(voxmesh PRIVATE VOXMESH_TEMPLATES_DIR="${CMAKE_SOURCE_DIR}/templates")
