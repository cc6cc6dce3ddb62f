# Kernel test: mwd-probe-linux sampling on gpio-sim. The mux address lines A0..A2 (gpio-sim lines
# 0..2, outputs of the probe) are read back through sim_gpioN/value at every conversion and must
# equal the poll sequence's addresses; each conversion is taken on a data-ready edge (line 4,
# driven by mwd-drdy-gen through sim_gpio4/pull); the sensor power line (3) is on while sampling,
# off after. Without data-ready edges every conversion must time out (counted, exit 1).
. ./lib.sh
S=$MWD_GPIO_SIM_SYSFS
L=$MWD_GPIO_SIM_LABEL
run_probe() { # VARIANT FRAMES OUT
    mwd-probe-linux --adc sim --gpiochip "$L" --drdy --mux-readback "$S" --no-can --slot-us 4000 --drdy-timeout-us 100000 \
        --variant "$1" --frames "$2" > "$3" 2>&1
}
mwd-drdy-gen "$S/sim_gpio4" 500 0 &
gen=$!
sleep 0.2
( sleep 0.5; cat "$S/sim_gpio3/value" > /tmp/power_during ) &
pw=$!
run_probe 1 40 /tmp/v1.out; rc=$?
cat /tmp/v1.out
check "variant 1: exit 0 (no conversion lost)" [ "$rc" -eq 0 ]
check "variant 1: 320 conversions, each on a fresh data-ready edge" [ "$(val drdy_edges /tmp/v1.out)" = 320 ]
check "variant 1: no data-ready timeout" [ "$(val drdy_timeouts /tmp/v1.out)" = 0 ]
check "variant 1: 320 mux read-backs, 0 mismatches" [ "$(val mux_readbacks /tmp/v1.out)/$(val mux_mismatches /tmp/v1.out)" = 320/0 ]
want=$(for i in 1 2 3 4 5 6 7 8; do printf '0,1,2,3,4,5,6,7,'; done | sed 's/,$//')
check "variant 1: read-back address sequence = 0..7 repeated" [ "$(val mux_trace /tmp/v1.out)" = "$want" ]
check "variant 1: frames 40, dropped 0, lost by seq 0" \
    [ "$(val frames /tmp/v1.out)/$(val dropped_conversions /tmp/v1.out)/$(val lost_by_seq /tmp/v1.out)" = 40/0/0 ]
wait "$pw"
check "sensor power line on while sampling (sim_gpio3/value = 1)" [ "$(cat /tmp/power_during)" = 1 ]
check "sensor power line off after exit" [ "$(cat "$S/sim_gpio3/value")" = 0 ]

run_probe 3 20 /tmp/v3.out; rc=$?
cat /tmp/v3.out
want=$(for i in 1 2 3 4 5 6 7 8; do printf '0,3,1,4,2,5,6,7,'; done | sed 's/,$//')
check "variant 3: read-back sequence = gx mx gy my gz mz vsup temp = 0,3,1,4,2,5,6,7" [ "$(val mux_trace /tmp/v3.out)" = "$want" ]
check "variant 3: exit 0, 0 mismatches" [ "$rc/$(val mux_mismatches /tmp/v3.out)" = 0/0 ]
kill "$gen"; wait "$gen" 2>/dev/null

# No edges: the data-ready wait must time out, conversion by conversion.
echo pull-down > "$S/sim_gpio4/pull"
run_probe 1 3 /tmp/none.out; rc=$?
cat /tmp/none.out
check "no data-ready edges: exit 1, 24 timeouts = 24 dropped conversions" \
    [ "$rc/$(val drdy_timeouts /tmp/none.out)/$(val dropped_conversions /tmp/none.out)" = 1/24/24 ]
finish
