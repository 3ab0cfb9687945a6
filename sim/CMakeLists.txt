# sim/: time, ports, params, stats, tracing, and the job/image/volume types.
# Knows nothing about the rendering algorithm beyond plain data types.
add_library(vpsim_sim STATIC
  math.cpp
  params.cpp
  stats.cpp
  vcd.cpp
  volume.cpp
)
target_include_directories(vpsim_sim PUBLIC ${VPSIM_SOURCE_ROOT})
target_link_libraries(vpsim_sim PUBLIC glm::glm fmt::fmt nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp)
