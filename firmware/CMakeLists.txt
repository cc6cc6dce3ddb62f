add_library(mwd_firmware INTERFACE)
target_include_directories(mwd_firmware INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mwd_firmware INTERFACE mwd_algo mwd_hal)
