cmake_minimum_required(VERSION 3.22)
project(vpsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (Release or Debug)" FORCE)
endif()

option(VPSIM_WERROR "Treat compiler warnings as errors" ON)
option(VPSIM_FUZZ "Build the parsers' fuzz harnesses as libFuzzer binaries (clang; scripts/fuzz.sh)" OFF)
add_compile_options(-Wall -Wextra)
# Position-independent code, so the Python module (testbench/python) can link the libraries
# into a shared object; -fno-semantic-interposition keeps the inlining -fPIE code gets
# (docs/host-api.md, "Build").
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)
if(VPSIM_WERROR)
  add_compile_options(-Werror)
endif()
# Profile-guided optimisation (scripts/build_pgo.sh; docs/performance.md, "Profile-guided
# build"): "generate" builds an instrumented vpsim that writes its profile next to the object
# files when it runs, "use" builds from that profile. Functions the training runs did not
# reach keep the normal optimisation (-fprofile-partial-training), and so do the objects of a
# library that vpsim does not link (they have no profile: -Wno-missing-profile).
set(VPSIM_PGO "" CACHE STRING "Profile-guided optimisation: empty (off), generate or use")
if(VPSIM_PGO STREQUAL "generate")
  add_compile_options(-fprofile-generate -fprofile-update=prefer-atomic)
  add_link_options(-fprofile-generate)
elseif(VPSIM_PGO STREQUAL "use")
  add_compile_options(-fprofile-use -fprofile-partial-training -Wno-missing-profile)
elseif(NOT VPSIM_PGO STREQUAL "")
  message(FATAL_ERROR "VPSIM_PGO is '${VPSIM_PGO}': it must be empty (off), generate or use")
endif()

# Third-party libraries: all Debian packages (see scripts/setup.sh).
find_package(glm REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(GDCM REQUIRED)
find_package(TIFF REQUIRED)
# Debian's NIFTIConfig.cmake points at files that are not installed; find the libraries directly.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_IO_LIBRARY niftiio REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
add_library(vpsim_nifti INTERFACE)
target_include_directories(vpsim_nifti INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(vpsim_nifti INTERFACE ${NIFTI_IO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB m)
find_package(GTest REQUIRED)

enable_testing()
set(VPSIM_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

# One library per folder; the dependency direction is checked by scripts/check_layering.py.
add_subdirectory(sim)
add_subdirectory(rtl_models)
add_subdirectory(memory)
add_subdirectory(pipelines)
add_subdirectory(sequencer)
add_subdirectory(testbench)

add_test(NAME layering
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layering.py
                 ${CMAKE_CURRENT_SOURCE_DIR})
