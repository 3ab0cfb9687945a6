# One GoogleTest executable per *_test.cpp. Tests find ../shared/data through
# VPSIM_DATA_DIR (default: <source root>/../shared/data) and skip with a message if absent.
include(GoogleTest)
set(VPSIM_INPUT_LAYER_TESTS volume_io_test volume_io_robust_test volume_io_formats_test scene_test
    scene_ranges_test image_io_test sim_core_test sim_stats_params_test memory_refresh_bound_test)
file(GLOB TEST_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# The tests' own code is compiled at -O1 in optimised builds (the libraries they test keep the
# build type's -O3 or -O2): half the compile time of the template-heavy test files, which are
# most of a clean build, for test code that spends its time in the libraries (docs/testing.md).
set(VPSIM_TEST_OPT_FLAGS "-O1" CACHE STRING
    "Optimisation flags of the test executables' own code in Release and RelWithDebInfo builds")
foreach(src ${TEST_SRCS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:${VPSIM_TEST_OPT_FLAGS}>)
  if(name IN_LIST VPSIM_INPUT_LAYER_TESTS)  # only the input layer, so its builds stay small
    target_link_libraries(${name} PRIVATE vpsim_scene vpsim_image_io vpsim_volume_io vpsim_memory
                          GTest::gtest GTest::gtest_main)
  else()
    target_link_libraries(${name} PRIVATE vpsim_scene vpsim_golden vpsim_image_io vpsim_volume_io
                          vpsim_sequencer vpsim_functional vpsim_cycle vpsim_cycle_check
                          GTest::gtest GTest::gtest_main)
  endif()
  if(name MATCHES "^geometry_")  # embedded polygons (testbench/geometry)
    target_link_libraries(${name} PRIVATE vpsim_geometry)
  endif()
  if(name MATCHES "^vli_")  # the host API (testbench/vli)
    target_link_libraries(${name} PRIVATE vpsim_vli)
  endif()
  if(name STREQUAL "memory_bench_figures_test")  # measures with mem-bench's own code
    target_link_libraries(${name} PRIVATE vpsim_membench)
  endif()
  if(name STREQUAL "command_stream_test")  # the USB transport's enumeration and errors
    target_link_libraries(${name} PRIVATE vpsim_board)
  endif()
  if(name STREQUAL "volume_io_robust_test")  # writes compressed DICOM files with GDCM
    target_link_libraries(${name} PRIVATE gdcmMSFF gdcmDSED gdcmCommon)
  endif()
  if(name STREQUAL "volume_io_formats_test")  # writes DICOM and DICOMDIR (GDCM), TIFF (libtiff)
    target_link_libraries(${name} PRIVATE gdcmMSFF gdcmDSED gdcmCommon TIFF::TIFF)
  endif()
  target_compile_definitions(${name} PRIVATE VPSIM_SOURCE_ROOT="${VPSIM_SOURCE_ROOT}"
                             VPSIM_BINARY_DIR="${CMAKE_BINARY_DIR}")
  # *_heavy_test executables are labelled "heavy" and skip themselves unless VPSIM_HEAVY=1
  # (run it with: VPSIM_HEAVY=1 ctest -L heavy).
  # The input layer's tests (readers, scene files, images, params) are labelled "input": the
  # sanitizer run in CI (scripts/sanitize.sh --input-layer) builds and runs only these.
  set(props)
  if(name MATCHES "_heavy_test$")
    set(props PROPERTIES LABELS heavy)
  elseif(name IN_LIST VPSIM_INPUT_LAYER_TESTS)
    set(props PROPERTIES LABELS input)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} DISCOVERY_TIMEOUT 60 ${props})
endforeach()

# Everything `ctest -L input` runs (scripts/sanitize.sh --input-layer builds this target; the
# fuzz replays join it in testbench/fuzz).
add_custom_target(input_layer_tests DEPENDS ${VPSIM_INPUT_LAYER_TESTS})
