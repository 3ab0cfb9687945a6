# testbench/: executables, golden reference, readers/writers, tests, benchmarks.
# Each subfolder is one library; sources are globbed so a new file needs no edit here.
function(vpsim_folder_library name dir)
  file(GLOB SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  add_library(${name} STATIC ${SRCS})
  target_include_directories(${name} PUBLIC ${VPSIM_SOURCE_ROOT})
endfunction()

# The golden and functional renderers draw bands of image rows on several threads with
# OpenMP (gcc's libgomp, part of the compiler; docs/performance.md, "Threads").
find_package(OpenMP REQUIRED COMPONENTS CXX)

# golden/: double-precision references; uses sim/ only (checked by the layering test).
vpsim_folder_library(vpsim_golden golden)
target_link_libraries(vpsim_golden PUBLIC vpsim_sim OpenMP::OpenMP_CXX)

# volume_io/: readers for NRRD, NIfTI, DICOM, raw, VTI, VTK, SLC, TIFF, NumPy .npy.
vpsim_folder_library(vpsim_volume_io volume_io)
target_link_libraries(vpsim_volume_io PUBLIC vpsim_sim PRIVATE ZLIB::ZLIB vpsim_nifti
                      gdcmMSFF gdcmDSED gdcmCommon TIFF::TIFF)

# image_io/: OpenEXR and PNG output, image comparison.
vpsim_folder_library(vpsim_image_io image_io)
target_link_libraries(vpsim_image_io PUBLIC vpsim_sim PRIVATE OpenEXR::OpenEXR PNG::PNG)

# geometry/: embedded polygons (docs/geometry.md): meshes through Assimp (Debian
# libassimp-dev), rasterised offscreen with OpenGL through Mesa OSMesa (libosmesa6-dev; no
# display needed), colour and depth layers, the multi-pass driver. Host side only.
find_package(assimp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
vpsim_folder_library(vpsim_geometry geometry)
target_link_libraries(vpsim_geometry PUBLIC vpsim_sim PRIVATE vpsim_image_io assimp::assimp
                      PkgConfig::OSMESA)

# scene/: YAML scene files, procedural phantoms, transfer-function tables.
vpsim_folder_library(vpsim_scene scene)
target_link_libraries(vpsim_scene PUBLIC vpsim_sim vpsim_volume_io PRIVATE yaml-cpp vpsim_image_io)

# functional/: the bit-true functional renderer (tier 2) and its error report.
vpsim_folder_library(vpsim_functional functional)
target_link_libraries(vpsim_functional PUBLIC vpsim_sim vpsim_pipelines vpsim_sequencer vpsim_golden
                      OpenMP::OpenMP_CXX)

# cycle/: the cycle-accurate chip run (--mode cycle).
vpsim_folder_library(vpsim_cycle cycle)
target_link_libraries(vpsim_cycle PUBLIC vpsim_sequencer vpsim_functional vpsim_golden vpsim_sim CLI11::CLI11)
# cycle/check/: identity checks of the cycle model against the functional one (tests only).
vpsim_folder_library(vpsim_cycle_check cycle/check)
target_link_libraries(vpsim_cycle_check PUBLIC vpsim_cycle vpsim_functional vpsim_scene GTest::gtest)

# vli/: the host API in the shape of VLI (docs/host-api.md) over the scene and every tier.
vpsim_folder_library(vpsim_vli vli)
target_link_libraries(vpsim_vli PUBLIC vpsim_sim vpsim_scene PRIVATE vpsim_volume_io
                      vpsim_golden vpsim_functional vpsim_cycle vpsim_sequencer)
set_target_properties(vpsim_vli PROPERTIES POSITION_INDEPENDENT_CODE ON)

# membench/: the memory system on its own (`vpsim mem-bench`, `vpsim-mem-bench`).
add_library(vpsim_membench STATIC ${CMAKE_CURRENT_SOURCE_DIR}/membench/mem_bench.cpp)
target_include_directories(vpsim_membench PUBLIC ${VPSIM_SOURCE_ROOT})
target_link_libraries(vpsim_membench PUBLIC vpsim_memory vpsim_sim)
add_executable(vpsim-mem-bench ${CMAKE_CURRENT_SOURCE_DIR}/membench/mem_bench_main.cpp)
target_link_libraries(vpsim-mem-bench PRIVATE vpsim_membench CLI11::CLI11)
set_target_properties(vpsim-mem-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# board/: the USB link to a prototype board of the chip (libusb-1.0, Debian libusb-1.0-0-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
vpsim_folder_library(vpsim_board board)
target_link_libraries(vpsim_board PUBLIC vpsim_sequencer vpsim_sim PRIVATE PkgConfig::LIBUSB)

# cli/: the vpsim executable.
file(GLOB CLI_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(vpsim ${CLI_SRCS})
target_link_libraries(vpsim PRIVATE vpsim_scene vpsim_geometry vpsim_golden vpsim_image_io vpsim_volume_io
                      vpsim_sequencer vpsim_functional vpsim_cycle vpsim_membench vpsim_board CLI11::CLI11
                      nlohmann_json::nlohmann_json)
set_target_properties(vpsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(VPSIM_PGO STREQUAL "use")
  # With profile feedback GCC 12 inlines nlohmann::json's destructor (the stack vector of its
  # non-recursive destroy) far enough to warn that it frees a non-heap object; the vector is
  # heap-allocated (a false positive of -Wfree-nonheap-object in a third-party header).
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cli/describe.cpp PROPERTIES
                              COMPILE_OPTIONS -Wno-free-nonheap-object)
endif()

# table1/: the paper's Table 1 (interpolation multiplies per sample), counted
# (`vpsim-table1`, docs/exploration.md).
add_executable(vpsim-table1 ${CMAKE_CURRENT_SOURCE_DIR}/table1/table1_main.cpp)
target_link_libraries(vpsim-table1 PRIVATE vpsim_scene vpsim_golden vpsim_sequencer CLI11::CLI11
                      fmt::fmt)
set_target_properties(vpsim-table1 PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# The command on a small default scene: the three rows with their exact figures (shear-image
# order at z sampling 1: 3.0000, z 0, the chip's pass-through of voxel slices); a bad key and
# a missing scene file are refused with a named error, and no table.
add_test(NAME table1_command
         COMMAND vpsim-table1 -p volume.phantom.size=[24,24,24] -p camera.image=[32,32]
                 -p z_sampling=1)
set_tests_properties(table1_command PROPERTIES PASS_REGULAR_EXPRESSION
  "shear-image order[^\n]*z sampling 1[)] [|] [0-9]+ [|] 3[.]0000 [(]z 0[.]0000 [+] x-y 3[.]0000[)] [|] 4 [|]\n[^\n]*shear-warp[^\n]*[|] 3[.]0000 [|] 3 [|]\n[^\n]*full image order[^\n]*[|] 7[.]0000 [|] 7 [|]")
add_test(NAME table1_command_refuses_bad_key COMMAND vpsim-table1 -p bogus.key=1)
set_tests_properties(table1_command_refuses_bad_key PROPERTIES PASS_REGULAR_EXPRESSION
  "^vpsim-table1: error [[]UnknownKey[]]: -p bogus[.]key=1: 'bogus' is an unknown key\n$")
add_test(NAME table1_command_refuses_missing_scene COMMAND vpsim-table1 no-such-scene.yaml)
set_tests_properties(table1_command_refuses_missing_scene PROPERTIES PASS_REGULAR_EXPRESSION
  "^vpsim-table1: error [[][A-Za-z]+[]]: cannot open scene file 'no-such-scene[.]yaml'")

# vpsim render with embedded polygons (docs/geometry.md): the layers and one line per pass; a
# one-frame check (--reference) refused by name.
set(VPSIM_GEOMETRY_SCENE ${VPSIM_SOURCE_ROOT}/testbench/geometry/scenes/phantom_quads/scene.yaml)
add_test(NAME geometry_render_command
         COMMAND vpsim render ${VPSIM_GEOMETRY_SCENE} --mode functional --no-png
                 -o geometry_render_command.exr)
set_tests_properties(geometry_render_command PROPERTIES PASS_REGULAR_EXPRESSION
  "geometry: [0-9]+ opaque fragments, 2 translucent layer[(]s[)] [(][0-9]+ fragments[)], 3 pass[(]es[)][^\n]*\npass 1: the camera [.][.] layer 1: [1-9][0-9]* samples, digest [0-9a-f]+, [1-9][0-9]* fragments behind\npass 2: layer 1 [.][.] layer 2: [^\n]*\npass 3: layer 2 [.][.] the opaque layer: [^\n]*\npasses total: [1-9][0-9]* samples\n")
add_test(NAME geometry_render_refuses_reference
         COMMAND vpsim render ${VPSIM_GEOMETRY_SCENE} --mode functional --reference golden
                 --no-png -o geometry_render_refused.exr)
set_tests_properties(geometry_render_refuses_reference PROPERTIES PASS_REGULAR_EXPRESSION
  "vpsim: error [[]BadOption[]]: --reference: not with embedded geometry")
# The multi-pass sequence in the cycle tier: each pass's samples and digest equal the
# functional tier's (the pass lines without the cycle counts); fails on an empty output too.
add_test(NAME geometry_render_cycle_equals_functional
         COMMAND sh -c "f=$($<TARGET_FILE:vpsim> render $1 --mode functional --no-png -o gf.exr | grep '^pass [0-9]') && c=$($<TARGET_FILE:vpsim> render $1 --mode cycle --no-png -o gc.exr | grep '^pass [0-9]' | sed 's/, [0-9]* cycles//') && echo \"$f\" && echo \"$c\" && [ -n \"$f\" ] && [ \"$f\" = \"$c\" ]"
                 sh ${VPSIM_GEOMETRY_SCENE})

add_subdirectory(tests)

# python/: the Python bindings of the host API (vli/).
add_subdirectory(python)

# fuzz/: fuzz harnesses of the input parsers (replayed as tests; libFuzzer with VPSIM_FUZZ).
add_subdirectory(fuzz)

# bench/: Google Benchmark microbenchmarks (not built by default, not in ctest: `--target bench`).
add_subdirectory(bench)

# The stats.json comparison of scripts/compare_stats.py (docs/performance.md): its own cases.
add_test(NAME compare_stats_selftest
         COMMAND python3 ${VPSIM_SOURCE_ROOT}/scripts/compare_stats.py --self-test)
# The before/after matrix of scripts/identity_check.py (docs/performance.md): its own cases.
add_test(NAME identity_check_selftest
         COMMAND python3 ${VPSIM_SOURCE_ROOT}/scripts/identity_check.py --self-test)

# End-to-end checks of the executable.
add_test(NAME cli_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_smoke.sh
                                $<TARGET_FILE:vpsim> ${VPSIM_SOURCE_ROOT})
# Every refusal is "vpsim: error [Code]: message" with exit status 2 (inputs made by the test).
add_test(NAME cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_errors.sh
                                 $<TARGET_FILE:vpsim> ${VPSIM_SOURCE_ROOT})
# scripts/bench_vs_vtk.py's scene translation (the benchmark itself is not a test: too slow).
add_test(NAME bench_vs_vtk_translate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/bench_vs_vtk_translate.sh
                                 $<TARGET_FILE:vpsim> ${VPSIM_SOURCE_ROOT}
                                 ${CMAKE_BINARY_DIR}/pyvenv/bin/python)
# scripts/update_bittrue_digests.sh refuses a case that misses its budget and writes nothing
# (run on copies of two procedural cases of testbench/regress_bittrue/).
add_test(NAME update_bittrue_digests COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/update_digests_test.sh
                                             $<TARGET_FILE_DIR:vpsim> ${VPSIM_SOURCE_ROOT})
# vpsim describe lists every parameter and counter it describes (testbench/tests/describe_test.py).
add_test(NAME describe_schema COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/describe_test.py
                                      $<TARGET_FILE:vpsim> ${VPSIM_SOURCE_ROOT})
# Epoch counters in stats.json (testbench/tests/epoch_counters_test.py).
add_test(NAME epoch_counters COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/epoch_counters_test.py
                                     $<TARGET_FILE:vpsim>)
# scripts/sweep.py on a LocalCluster: interrupted, resumed, results table (needs build/pyvenv
# from scripts/setup.sh; testbench/tests/sweep_test.py).
add_test(NAME sweep_resume COMMAND ${CMAKE_BINARY_DIR}/pyvenv/bin/python
                                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/sweep_test.py
                                   ${VPSIM_SOURCE_ROOT} $<TARGET_FILE:vpsim>)
# scripts/error_vs_runtime.py --quick on a 16^3 phantom: one fixed reference (recomputed by the
# test), the table's columns, the sample and cycle trends physics requires (build/pyvenv: OpenEXR).
add_test(NAME error_vs_runtime COMMAND ${CMAKE_BINARY_DIR}/pyvenv/bin/python
                                       ${CMAKE_CURRENT_SOURCE_DIR}/tests/error_vs_runtime_test.py
                                       $<TARGET_FILE_DIR:vpsim> ${VPSIM_SOURCE_ROOT}/scripts/error_vs_runtime.py)
