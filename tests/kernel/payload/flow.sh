# Kernel test: the flow switch (--flow-line) on a gpio-sim input line, read by mwd-probe-linux
# before every frame and seen on vcan0 in the MWD_Dynamics frames (one per 1 s dynamics period,
# id 0x18D00180 for node 0; Flow = bits 14..15: 0 OFF, 1 ON, 3 NO_INPUT), decoded from candump's
# capture bit by bit (not through mwd-decode). (Whether ON rules out STATIC is not checked here:
# the sim's sine torsion never rests; the directional module's own tests do that.)
#  (a) mwd-sim line 5 driven through sim_gpio5/pull: low 3 s, high 3 s, low 3 s → Flow OFF, ON, OFF
#      (in that order, nothing else); the probe's counters agree.
#  (b) :active-low: high → OFF, then low → ON.
#  (c) a read error: the flow line on a second gpio-sim chip whose device is removed while the
#      probe runs (configfs live = 0: every read then fails with ENODEV) → Flow ON, then NO_INPUT;
#      the probe runs on (dynamics frames keep coming, nothing lost), flow_read_errors > 0.
. ./lib.sh
S=$MWD_GPIO_SIM_SYSFS
L=$MWD_GPIO_SIM_LABEL
DYN=18D00180

# flows CAPTURE: the Flow value of every MWD_Dynamics frame, one per line
flows() { awk -v id="$DYN" '$3 ~ "^" id "#" { split($3, a, "#"); h = index("0123456789ABCDEF", toupper(substr(a[2], 3, 1))) - 1; print int(h / 4) }' "$1"; }
# runs: collapse repeated values ("0 0 1 1 1 0" → "0 1 0")
runs() { awk 'NR == 1 || $1 != p { printf "%s%s", (NR > 1 ? " " : ""), $1 } { p = $1 } END { print "" }'; }
count() { grep -c "^$1\$" "$2" || true; }

# start_probe NAME FLOW_ARG: candump + probe on vcan0 (sim ADC on mwd-sim, default rate)
start_probe() {
    candump -L vcan0 > "/tmp/$1.log" 2>/dev/null &
    dump=$!
    wait_rcv vcan0 1
    mwd-probe-linux --adc sim --gpiochip "$L" --can vcan0 --flow-line "$2" > "/tmp/$1.out" 2> "/tmp/$1.err" &
    probe=$!
    wait_rcv vcan0 2
}
stop_probe() { # NAME
    stop "$probe"; rc=$?
    sleep 0.3
    stop "$dump"
    cat "/tmp/$1.out" "/tmp/$1.err"
    flows "/tmp/$1.log" > "/tmp/$1.flows"
    echo "$1: MWD_Dynamics Flow values: $(tr '\n' ' ' < "/tmp/$1.flows")"
    return $rc
}

# ---- (a) active-high on mwd-sim line 5 -------------------------------------------------------
echo pull-down > "$S/sim_gpio5/pull"
start_probe a "$L:5"
sleep 3; echo pull-up > "$S/sim_gpio5/pull"
sleep 3; echo pull-down > "$S/sim_gpio5/pull"
sleep 3
stop_probe a; rc=$?
check "(a) probe exit 0" [ "$rc" -eq 0 ]
check "(a) Flow OFF, ON, OFF in that order (line low, high, low)" [ "$(runs < /tmp/a.flows)" = "0 1 0" ]
check "(a) at least 2 periods ON and 2 OFF (3 s each)" [ "$(count 1 /tmp/a.flows)" -ge 2 -a "$(count 0 /tmp/a.flows)" -ge 4 ]
check "(a) counters: flow=OFF flow_line=$L:5, no read error" \
    [ "$(val flow /tmp/a.out)/$(val flow_line /tmp/a.out)/$(val flow_read_errors /tmp/a.out)" = "OFF/$L:5/0" ]
fr=$(val flow_reads /tmp/a.out); fon=$(val flow_on_reads /tmp/a.out); foff=$(val flow_off_reads /tmp/a.out)
echo "(a) flow_reads=$fr on=$fon off=$foff frames=$(val frames /tmp/a.out)"
check "(a) one read per frame: flow_reads = frames = on + off reads" \
    [ "$fr" = "$(val frames /tmp/a.out)" -a "$((fon + foff))" = "$fr" ]
check "(a) on reads: a sixth to a half of them (3 s high of about 9 s)" [ "$((fon * 6))" -gt "$fr" -a "$((fon * 2))" -lt "$fr" ]
check "(a) nothing lost" [ "$(val lost_by_seq /tmp/a.out)/$(val dropped_conversions /tmp/a.out)" = 0/0 ]

# ---- (b) active-low: high = OFF, low = ON ----------------------------------------------------
echo pull-up > "$S/sim_gpio5/pull"
start_probe b "$L:5:active-low"
sleep 3; echo pull-down > "$S/sim_gpio5/pull"
sleep 3
stop_probe b; rc=$?
check "(b) active-low: Flow OFF then ON (line high, then low); exit 0" [ "$(runs < /tmp/b.flows)/$rc" = "0 1/0" ]
check "(b) counters: flow=ON, no read error" [ "$(val flow /tmp/b.out)/$(val flow_read_errors /tmp/b.out)" = ON/0 ]
echo pull-down > "$S/sim_gpio5/pull"

# ---- (c) a read error: the flow line's chip goes away ------------------------------------------
G2=/sys/kernel/config/gpio-sim/flow
mkdir -p "$G2/bank0" && echo 1 > "$G2/bank0/num_lines" && echo mwd-flow > "$G2/bank0/label" && echo 1 > "$G2/live"
S2=/sys/devices/platform/$(cat "$G2/dev_name")/$(cat "$G2/bank0/chip_name")
n=0; while [ ! -e "$S2/sim_gpio0/pull" ] && [ $n -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
echo "second gpio-sim chip: $S2"
echo pull-up > "$S2/sim_gpio0/pull"
start_probe c mwd-flow:0
sleep 3
echo 0 > "$G2/live"
sleep 4
alive=0; kill -0 "$probe" 2>/dev/null && alive=1
stop_probe c; rc=$?
check "(c) Flow ON, then NO_INPUT once the chip is gone" [ "$(runs < /tmp/c.flows)" = "1 3" ]
check "(c) the probe ran on: alive 4 s after, exit 0, at least 3 periods NO_INPUT" \
    [ "$alive/$rc" = 1/0 -a "$(count 3 /tmp/c.flows)" -ge 3 ]
check "(c) counters: flow=NO_INPUT, flow_read_errors > 0, nothing lost" \
    [ "$(val flow /tmp/c.out)" = NO_INPUT -a "$(val flow_read_errors /tmp/c.out)" -gt 0 -a \
      "$(val lost_by_seq /tmp/c.out)/$(val dropped_conversions /tmp/c.out)" = 0/0 ]
check "(c) reported once on stderr" [ "$(grep -c 'flow line mwd-flow:0: read failed' /tmp/c.err)" = 1 ]
check "(a)..(c) no allocation in the sampling loop (reads, errors and the message included)" \
    [ "$(val heap_allocs_in_loop /tmp/a.out)/$(val heap_allocs_in_loop /tmp/b.out)/$(val heap_allocs_in_loop /tmp/c.out)" = 0/0/0 ]

# ---- refused values ----------------------------------------------------------------------------
mwd-probe-linux --adc sim --no-can --flow-line "$L" --frames 1 > /tmp/bad.out 2>&1; rc=$?
cat /tmp/bad.out
check "--flow-line without an offset: exit 2" [ "$rc" = 2 ]
check "--flow-line without an offset: the message says what to write" grep -q 'write CHIP:OFFSET or CHIP:OFFSET:active-low' /tmp/bad.out
mwd-probe-linux --adc sim --gpiochip "$L" --no-can --flow-line "$L:4" --frames 1 > /tmp/busy.out 2>&1; rc=$?
cat /tmp/busy.out
check "--flow-line on the probe's own data-ready line: exit 2 (busy)" [ "$rc" = 2 ]
finish
