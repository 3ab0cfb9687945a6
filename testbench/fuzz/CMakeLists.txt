# fuzz/: one fuzz harness per input parser (fuzz_<name>.cpp, a LLVMFuzzerTestOneInput each),
# the seed-corpus generator, and the replay driver. docs/testing.md says how to run them.
#
#   default build (GCC): fuzz_replay_<name> runs the seed corpus and the checked-in crashers
#                        (regressions/<name>/) through the harness; a ctest test per harness.
#   -DVPSIM_FUZZ=ON (clang, scripts/fuzz.sh): fuzz_<name> are libFuzzer binaries; the `fuzz`
#                        target runs each for VPSIM_FUZZ_SECONDS with a fixed seed.
set(VPSIM_FUZZ_HARNESSES nrrd nifti dicom vti vtk slc tiff npy raw scene stream)
set(VPSIM_FUZZ_SECONDS 30 CACHE STRING "Seconds the fuzz target runs each harness")
set(FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(FUZZ_SEEDS ${CMAKE_BINARY_DIR}/fuzz-seeds)

add_executable(vpsim-fuzz-seeds ${FUZZ_DIR}/seeds.cpp)
target_link_libraries(vpsim-fuzz-seeds PRIVATE vpsim_scene ZLIB::ZLIB gdcmMSFF gdcmDSED
                      gdcmCommon TIFF::TIFF)
file(GLOB FUZZ_SEED_SCENES CONFIGURE_DEPENDS ${VPSIM_SOURCE_ROOT}/testbench/regress/*/scene.yaml)
add_custom_command(
  OUTPUT ${FUZZ_SEEDS}/.stamp
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${FUZZ_SEEDS}
  COMMAND vpsim-fuzz-seeds ${FUZZ_SEEDS} ${VPSIM_SOURCE_ROOT}
  COMMAND ${CMAKE_COMMAND} -E touch ${FUZZ_SEEDS}/.stamp
  DEPENDS vpsim-fuzz-seeds ${FUZZ_SEED_SCENES}
  COMMENT "Writing the fuzz seed corpora")
add_custom_target(fuzz_seeds ALL DEPENDS ${FUZZ_SEEDS}/.stamp)

# The stream harness's seeds need the chip: their own generator and folder.
add_executable(vpsim-fuzz-stream-seeds ${FUZZ_DIR}/stream_seeds.cpp)
target_link_libraries(vpsim-fuzz-stream-seeds PRIVATE vpsim_scene vpsim_sequencer)
set(FUZZ_STREAM_SEEDS ${CMAKE_BINARY_DIR}/fuzz-seeds-stream)
add_custom_command(
  OUTPUT ${FUZZ_STREAM_SEEDS}/.stamp
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${FUZZ_STREAM_SEEDS}
  COMMAND vpsim-fuzz-stream-seeds ${FUZZ_STREAM_SEEDS}/stream
  COMMAND ${CMAKE_COMMAND} -E touch ${FUZZ_STREAM_SEEDS}/.stamp
  DEPENDS vpsim-fuzz-stream-seeds
  COMMENT "Writing the stream harness's seed corpus")
add_custom_target(fuzz_stream_seeds ALL DEPENDS ${FUZZ_STREAM_SEEDS}/.stamp)

# The stream harness drives the chip, so a fuzz tree with it builds the chip under the
# sanitizers; `scripts/fuzz.sh --input-tests` (CI) leaves it out (OFF), plain fuzz.sh keeps it.
option(VPSIM_FUZZ_STREAM "Fuzz the command-stream harness (builds the chip)" ON)
set(FUZZ_RUNS)
if(NOT VPSIM_FUZZ)  # the replay driver, compiled once for every harness
  add_library(vpsim_fuzz_replay_main OBJECT ${FUZZ_DIR}/replay_main.cpp)
endif()
foreach(h ${VPSIM_FUZZ_HARNESSES})
  if(VPSIM_FUZZ AND h STREQUAL "stream" AND NOT VPSIM_FUZZ_STREAM)
    continue()
  endif()
  set(inputs ${FUZZ_SEEDS}/${h})
  if(h STREQUAL "stream")
    set(inputs ${FUZZ_STREAM_SEEDS}/${h})
  endif()
  if(EXISTS ${FUZZ_DIR}/regressions/${h})
    list(APPEND inputs ${FUZZ_DIR}/regressions/${h})
  endif()
  if(VPSIM_FUZZ)
    add_executable(fuzz_${h} ${FUZZ_DIR}/fuzz_${h}.cpp)
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
    set(corpus ${CMAKE_BINARY_DIR}/fuzz-corpus/${h})
    # New inputs go to the first folder (the working corpus); the seeds and crashers are read.
    list(APPEND FUZZ_RUNS
         COMMAND ${CMAKE_COMMAND} -E make_directory ${corpus}
         COMMAND $<TARGET_FILE:fuzz_${h}> -seed=1 -max_total_time=${VPSIM_FUZZ_SECONDS}
                 -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1
                 -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz-crash-${h}- ${corpus} ${inputs})
    target_link_libraries(fuzz_${h} PRIVATE vpsim_scene vpsim_volume_io)
  else()
    add_executable(fuzz_replay_${h} ${FUZZ_DIR}/fuzz_${h}.cpp
                   $<TARGET_OBJECTS:vpsim_fuzz_replay_main>)
    target_link_libraries(fuzz_replay_${h} PRIVATE vpsim_scene vpsim_volume_io)
    add_dependencies(fuzz_replay_${h} fuzz_seeds)
    add_test(NAME fuzz_replay_${h} COMMAND fuzz_replay_${h} ${inputs})
    # The stream harness drives the chip (sequencer, memory, pipelines): not the input layer
    # the sanitizer step of CI builds alone.
    if(NOT h STREQUAL "stream")
      set_tests_properties(fuzz_replay_${h} PROPERTIES LABELS input)
      add_dependencies(input_layer_tests fuzz_replay_${h})
    endif()
  endif()
endforeach()
# The stream harness drives the chip, and its seeds come from their own generator.
if(VPSIM_FUZZ AND VPSIM_FUZZ_STREAM)
  target_link_libraries(fuzz_stream PRIVATE vpsim_sequencer)
elseif(NOT VPSIM_FUZZ)
  target_link_libraries(fuzz_replay_stream PRIVATE vpsim_sequencer)
  add_dependencies(fuzz_replay_stream fuzz_stream_seeds)
endif()
if(VPSIM_FUZZ)
  set(fuzz_deps fuzz_seeds)
  if(VPSIM_FUZZ_STREAM)
    list(APPEND fuzz_deps fuzz_stream_seeds)
  endif()
  add_custom_target(fuzz ${FUZZ_RUNS} DEPENDS ${fuzz_deps} USES_TERMINAL
                    COMMENT "Fuzzing each harness for ${VPSIM_FUZZ_SECONDS} s")
endif()
