# Host simulation board: native compiler, simulated ADC (hal/sim), host tools.
set(MWD_HAL_BACKEND sim)
