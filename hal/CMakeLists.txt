add_library(mwd_hal INTERFACE)
target_include_directories(mwd_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Simulated backends (host): a clock owned by the simulation, an ADC producing codes.
add_library(mwd_hal_sim INTERFACE)
target_include_directories(mwd_hal_sim INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(mwd_hal_sim INTERFACE mwd_hal)
