# Host simulation board: native compiler, simulated ADC (hal/sim), host tools.
set(MWD_HAL_BACKEND sim)
set(MWD_BOARD_INCLUDE ${CMAKE_CURRENT_LIST_DIR}/include ${CMAKE_CURRENT_LIST_DIR}/../common/include)
