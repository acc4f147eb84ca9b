include(GoogleTest)

# Synthetic label images and component counts shared by all suites.
add_library(voxmesh_testutil STATIC util/synthetic.cpp util/process.cpp util/components.cpp)
target_include_directories(voxmesh_testutil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxmesh_testutil PUBLIC voxmesh::image voxmesh::mesh)
target_compile_definitions(voxmesh_testutil PUBLIC
  VOXMESH_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data/real"
  VOXMESH_MESHCHECK="${CMAKE_SOURCE_DIR}/../shared/tools/meshcheck"
  VOXMESH_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
  VOXMESH_CLI="$<TARGET_FILE:voxmesh>")

# Under VOXMESH_SANITIZE every test (and the voxmesh CLI the tests run, which inherits
# the environment) reads the checked-in leak suppressions for third-party code, and
# UBSan prints a stack with each (fatal) finding. Two properties rather than one
# ENVIRONMENT list: gtest_discover_tests flattens list values in PROPERTIES.
set(VOXMESH_TEST_PROPERTIES TIMEOUT 900)
if(VOXMESH_SANITIZE)
  list(APPEND VOXMESH_TEST_PROPERTIES
       ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tools/lsan.supp:print_suppressions=0"
       ENVIRONMENT_MODIFICATION "UBSAN_OPTIONS=set:print_stacktrace=1")
endif()

# One GoogleTest executable per module: tests/<module>/*.cpp -> test_<module>.
#   voxmesh_test(module [LONG] [LONG_TESTS gtest_filter] [NO_UNITY] DEPS targets...)
# LONG labels every test of the module `long`; LONG_TESTS only those the filter matches
# (e.g. "Suite.Test:Other.*"). `ctest -LE long` is the quick run. Under VOXMESH_UNITY_BUILD
# the sources compile in batches of 5, so their anonymous-namespace helpers need distinct
# names; NO_UNITY compiles a module's files one by one (io: many same-named helpers).
# A listed module without test sources is a configuration error, not an empty suite.
# CTest starts tests in descending COST order when it has no timings of its own (a clean
# clone): long tests get COST 100 and COST n raises a module's other tests, so the slow
# ones start first instead of trailing the -j2 run alone.
function(voxmesh_test module)
  cmake_parse_arguments(T "LONG;NO_UNITY" "LONG_TESTS;COST" "DEPS" ${ARGN})
  if(NOT T_COST)
    set(T_COST 0)
  endif()
  file(GLOB SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT SOURCES)
    message(FATAL_ERROR "voxmesh_test(${module}): no test sources in "
                        "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp")
  endif()
  add_executable(test_${module} ${SOURCES})
  target_link_libraries(test_${module} PRIVATE ${T_DEPS} voxmesh_testutil GTest::gtest_main)
  if(VOXMESH_UNITY_BUILD AND NOT T_NO_UNITY)
    set_target_properties(test_${module} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
  endif()
  if(T_LONG)
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60
                         PROPERTIES ${VOXMESH_TEST_PROPERTIES} LABELS long COST 100)
  elseif(T_LONG_TESTS)
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 TEST_FILTER "${T_LONG_TESTS}"
                         PROPERTIES ${VOXMESH_TEST_PROPERTIES} LABELS long COST 100)
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${T_LONG_TESTS}"
                         PROPERTIES ${VOXMESH_TEST_PROPERTIES} COST ${T_COST})
  else()
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60
                         PROPERTIES ${VOXMESH_TEST_PROPERTIES} COST ${T_COST})
  endif()
endfunction()

voxmesh_test(core DEPS voxmesh::core)
voxmesh_test(image DEPS voxmesh::image)
voxmesh_test(itk DEPS voxmesh::itk)
voxmesh_test(mesh DEPS voxmesh::mesh TBB::tbb)
# Every transition case of the graded mesher (3 x 24840 small meshes: 30 s in Release,
# minutes under ASan) in the Release job.
voxmesh_test(voxel LONG_TESTS "Graded/TransitionCases.*" DEPS voxmesh::pipeline voxmesh::validate)
voxmesh_test(boundary DEPS voxmesh::pipeline voxmesh::validate)
voxmesh_test(quality DEPS voxmesh::quality)
voxmesh_test(optimize DEPS voxmesh::optimize voxmesh::pipeline voxmesh::validate voxmesh::io Ceres::ceres)
voxmesh_test(order DEPS voxmesh::order)
voxmesh_test(fem DEPS voxmesh::fem voxmesh::pipeline voxmesh::validate TBB::tbb)
voxmesh_test(validate DEPS voxmesh::validate voxmesh::pipeline)
# The graded and marching sphere-study methods solve FE problems at 4 mm (8 and 12 s in
# Release): Release job.
voxmesh_test(pipeline LONG_TESTS "SphereStudy.GradedMethods:SphereStudy.MarchingMethods" DEPS voxmesh::pipeline voxmesh::validate)
# Templates and fitting are ITK- and Ceres-heavy to compile (registration.cpp alone took
# 155 s under ASan) and their suites Ceres-heavy to run: the Release job only. With the
# CLI suite (below) that keeps the sanitiser job to the meshing core, IO, FEM and the
# optimiser, and CI within 40 minutes on 2 cores.
if(NOT VOXMESH_SANITIZE)
  # The meniscus parameter fits: 7-19 s each.
  voxmesh_test(templates COST 10
               LONG_TESTS "FitParamsReal.*:*QuarterMillimetre*:FitParams.RecoversKnownMeniscusParameters:FitParams.MirroredFrame:FitParams.SimilarityPoseFoldsTheScaleIntoTheLengths"
               DEPS voxmesh::templates voxmesh::itk voxmesh::io voxmesh::validate Ceres::ceres)
  # Whole fits (registration + repair, 4-17 s each) and the CalculiX solve.
  voxmesh_test(fit LONG_TESTS "FitPipeline.*:FitKnee.*:CalculixKnee.*:Repair.MappedMeniscus*"
               DEPS voxmesh::fit voxmesh::io voxmesh::validate voxmesh::pipeline)
endif()
voxmesh_test(io NO_UNITY DEPS voxmesh::io voxmesh::pipeline voxmesh::validate PkgConfig::VISTAIO
             VTK::IOImage)
# Slow (> 30 s in Release on the 2-core machine, or minutes under ASan): the referee over
# every element type and format, nibabel on an oblique knee, and improve's Ceres-only
# untangling (LM over every tangled node of the 8 mm phantom).
# The CLI suite runs the voxmesh executable (8.5 min of CPU under ASan, most of it the
# library code the module suites already run sanitised): the Release job only, so that
# the sanitiser job (.ci/run) neither builds nor runs it, keeping CI within 40 minutes.
if(NOT VOXMESH_SANITIZE)
  voxmesh_test(cli COST 10 DEPS voxmesh::io voxmesh::validate
               LONG_TESTS "FitCli.*:Graded/GradedReferee.*:TemplateFitCli.FitsAndWritesTheTemplateAndReport:ImproveCli.CeresAloneUntanglesWithoutTheLaplacianStart:EveryElementType/CliReferee.*:Coordinates.CentroidsLandInTheirVoxelsPerNibabel")
endif()
# Real segmentations at full resolution: 20 s to 11 min each.
# Every test there is long, which the sanitiser job (.ci/run) leaves out: sanitiser builds
# skip compiling them.
if(NOT VOXMESH_SANITIZE)
  voxmesh_test(real LONG DEPS voxmesh::io voxmesh::pipeline voxmesh::validate)
endif()
# The image reader fuzzer (tests/fuzz_support/image_fuzz.h): a smoke run and the
# regression files in the quick suite, a long run in the `long` label, and
# fuzz_image_readers for runs of any length.
add_library(voxmesh_imagefuzz STATIC fuzz_support/image_fuzz.cpp)
target_include_directories(voxmesh_imagefuzz PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxmesh_imagefuzz PUBLIC voxmesh::io PRIVATE ZLIB::ZLIB)
add_executable(fuzz_image_readers fuzz_support/fuzz_main.cpp)
target_link_libraries(fuzz_image_readers PRIVATE voxmesh_imagefuzz)
voxmesh_test(fuzz LONG_TESTS "ImageFuzz.LongRun" DEPS voxmesh_imagefuzz)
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

# ITK's bundled niftiio and Debian's nifticlib export the same symbols (nifti_image_read,
# ...) with different struct layouts: no program voxmesh builds may load ITK's NIfTI
# libraries. ldd lists what each binary loads, transitively.
find_program(LDD_EXE ldd)
if(LDD_EXE AND TARGET test_cli)
  add_test(NAME no_itk_niftiio
           COMMAND sh -c "out=$(${LDD_EXE} \"$@\") || exit 1; if echo \"$out\" | grep -i 'ITKniftiio\\|ITKIONIFTI'; then exit 1; fi; echo \"$out\" | grep -q libnifti2"
                   sh $<TARGET_FILE:voxmesh> $<TARGET_FILE:test_io> $<TARGET_FILE:test_itk>
                      $<TARGET_FILE:test_cli>)
endif()
