# The algorithm core: header-only, sees only its own headers and Eigen (no hal/, no firmware/).
add_library(mwd_algo INTERFACE)
target_include_directories(mwd_algo INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mwd_algo INTERFACE Eigen3::Eigen)
target_compile_definitions(mwd_algo INTERFACE EIGEN_NO_MALLOC EIGEN_MPL2_ONLY)

# Compile every header on its own, with nothing but algo/ and Eigen visible: proves the seal.
file(GLOB _algo_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/mwd/algo/*.hpp)
set(_seal_srcs)
foreach(h ${_algo_headers})
  get_filename_component(n ${h} NAME_WE)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/seal_${n}.cpp)
  file(WRITE ${src}.in "#include \"mwd/algo/${n}.hpp\"\n")
  configure_file(${src}.in ${src} COPYONLY)
  list(APPEND _seal_srcs ${src})
endforeach()
add_library(mwd_algo_seal OBJECT ${_seal_srcs})
target_link_libraries(mwd_algo_seal PRIVATE mwd_algo mwd_warnings)
