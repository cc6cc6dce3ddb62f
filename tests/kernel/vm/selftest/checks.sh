# Payload of selftest.sh, run with sh inside the VM (cwd /payload).
# Exit status = number of failed checks.
fails=0
pass() { echo "SELFTEST PASS: $*"; }
fail() { echo "SELFTEST FAIL: $*"; fails=$((fails + 1)); }

# (a) SocketCAN: cansend on vcan0 seen by a candump started before it.
candump -L -n 1 vcan0 > /tmp/candump.out 2>&1 &
dump=$!
# wait until candump's socket is bound (a receiver on vcan0), not a fixed sleep
n=0; until grep -q '^ *vcan0  *[0-9A-Fa-f]' /proc/net/can/rcvlist_all 2>/dev/null || [ "$n" -ge 100 ]; do sleep 0.1; n=$((n + 1)); done
cansend vcan0 123#DEADBEEF
n=0; while kill -0 "$dump" 2>/dev/null && [ "$n" -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
kill "$dump" 2>/dev/null
got=$(awk '{ print $2, $3 }' /tmp/candump.out)
if [ "$got" = "vcan0 123#DEADBEEF" ]; then
    pass "(a) cansend vcan0 123#DEADBEEF -> candump -n 1 vcan0 saw '$got'"
else
    fail "(a) candump saw '$(cat /tmp/candump.out)', wanted 'vcan0 123#DEADBEEF'"
fi

# (b) gpio-sim: edges on line 3 driven through sim_gpio3/pull, seen by gpiomon.
S=$MWD_GPIO_SIM_SYSFS
gpiomon --num-events=2 --format='%e %o' "$MWD_GPIO_SIM_LABEL" 3 > /tmp/gpiomon.out 2>&1 &
mon=$!
# wait until gpiomon holds line 3
n=0; until gpioinfo "$MWD_GPIO_SIM_LABEL" | grep -q 'line *3:.*"gpiomon"' || [ "$n" -ge 100 ]; do sleep 0.1; n=$((n + 1)); done
echo pull-up > "$S/sim_gpio3/pull"
sleep 0.3
echo pull-down > "$S/sim_gpio3/pull"
n=0; while kill -0 "$mon" 2>/dev/null && [ "$n" -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
kill "$mon" 2>/dev/null
events=$(tr '\n' ',' < /tmp/gpiomon.out)
if [ "$events" = "1 3,0 3," ]; then
    pass "(b) gpiomon $MWD_GPIO_SIM_LABEL 3: rising edge after pull-up, falling edge after pull-down"
else
    fail "(b) gpiomon output '$(cat /tmp/gpiomon.out)', wanted '1 3' then '0 3'"
fi

# (c) output: gpioset line 5 to 1, read back from sim_gpio5/value.
gpioset --mode=signal "$MWD_GPIO_SIM_LABEL" 5=1 &
set_pid=$!
n=0; v=$(cat "$S/sim_gpio5/value")
while [ "$v" != 1 ] && [ "$n" -lt 50 ]; do sleep 0.1; n=$((n + 1)); v=$(cat "$S/sim_gpio5/value"); done
kill "$set_pid" 2>/dev/null; wait "$set_pid" 2>/dev/null
if [ "$v" = 1 ]; then
    pass "(c) gpioset $MWD_GPIO_SIM_LABEL 5=1 -> sim_gpio5/value reads 1"
else
    fail "(c) sim_gpio5/value reads '$v' while gpioset holds 5=1"
fi

# (d) input: gpioget of line 4 follows sim_gpio4/pull.
echo pull-up > "$S/sim_gpio4/pull"
up=$(gpioget "$MWD_GPIO_SIM_LABEL" 4)
echo pull-down > "$S/sim_gpio4/pull"
down=$(gpioget "$MWD_GPIO_SIM_LABEL" 4)
if [ "$up" = 1 ] && [ "$down" = 0 ]; then
    pass "(d) gpioget $MWD_GPIO_SIM_LABEL 4: 1 after pull-up, 0 after pull-down"
else
    fail "(d) gpioget line 4 gave '$up' after pull-up, '$down' after pull-down"
fi

# (e) a host-built, dynamically linked C++ binary (libstdc++ via ldd) doing a
#     raw SocketCAN round trip on vcan1 (two sockets, the second receives).
if [ -x ./can_roundtrip ]; then
    if out=$(./can_roundtrip vcan1 2>&1); then
        pass "(e) host-built C++ binary: $out"
    else
        fail "(e) can_roundtrip: $out"
    fi
else
    echo "SELFTEST SKIP: (e) no C++ compiler on the host"
fi

echo "SELFTEST: $fails failed"
exit "$fails"
