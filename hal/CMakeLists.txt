add_library(mwd_hal INTERFACE)
target_include_directories(mwd_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
