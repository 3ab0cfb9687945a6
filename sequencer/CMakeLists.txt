# sequencer/: host-side view setup (host/), traversal and control, and the chip top.
file(GLOB_RECURSE SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vpsim_sequencer STATIC ${SRCS})
target_include_directories(vpsim_sequencer PUBLIC ${VPSIM_SOURCE_ROOT})
target_link_libraries(vpsim_sequencer PUBLIC vpsim_sim vpsim_pipelines vpsim_memory
                                             vpsim_rtl_models PRIVATE ZLIB::ZLIB)
