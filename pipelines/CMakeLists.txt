# pipelines/: see ARCHITECTURE.md §2. Sources are picked up from this folder.
file(GLOB_RECURSE SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vpsim_pipelines STATIC ${SRCS})
target_include_directories(vpsim_pipelines PUBLIC ${VPSIM_SOURCE_ROOT})
target_link_libraries(vpsim_pipelines PUBLIC vpsim_sim vpsim_rtl_models)
