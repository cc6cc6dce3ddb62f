# Kernel test: surface commands on vcan0 (cansend and canplayer) to a running mwd-probe-linux.
# Sequence (node 0): SET_MODE IDLE → ACCEPTED, telemetry stops; SET_METHOD NONE while IDLE →
# ACCEPTED; SET_MODE SAMPLING → ACCEPTED, telemetry again; SET_METHOD SEED while SAMPLING →
# UNSAFE_STATE; malformed ones: bad CRC → BAD_CRC, 4 bytes → BAD_LENGTH, unknown code 42 →
# UNKNOWN_COMMAND, REQUEST_SURVEY of the latest survey → OUT_OF_RANGE (the sim's sine torsion
# never rests, so no survey is kept), the same frame again → REPEATED; a command for node 5 →
# ignored, no ack. Each
# rejected command leaves the probe's state unchanged (method none, SAMPLING at exit). Then
# SET_RATES with the fast toolface off → ACCEPTED and no fast toolface frame afterwards.
. ./lib.sh
candump -L vcan0 > /tmp/cap.log 2>/dev/null &
dump=$!
wait_rcv vcan0 1
mwd-probe-linux --adc sim --gpiochip "$MWD_GPIO_SIM_LABEL" --can vcan0 > /tmp/probe.out 2> /tmp/probe.err &
probe=$!
wait_rcv vcan0 2
sleep 1
send() { cansend vcan0 "$(mwd-can-command "$@")"; sleep 0.4; }
send 0 1 8 0                 # SET_MODE IDLE
sleep 0.6
lines_idle0=$(wc -l < /tmp/cap.log); sleep 1; lines_idle1=$(wc -l < /tmp/cap.log)
send 0 2 2 0                 # SET_METHOD NONE (idle: allowed)
send 0 3 8 1                 # SET_MODE SAMPLING
sleep 0.5
lines_s0=$(wc -l < /tmp/cap.log); sleep 0.5; lines_s1=$(wc -l < /tmp/cap.log)
send 0 4 2 1                 # SET_METHOD SEED while sampling: UNSAFE_STATE
send 0 5 8 1 --bad-crc       # BAD_CRC
send 0 6 8 1 --dlc 4         # BAD_LENGTH
send 0 7 42                  # UNKNOWN_COMMAND
# canplayer: two frames with the same counter (the second one REPEATED), and one for node 5
c8=$(mwd-can-command 0 8 6); c5=$(mwd-can-command 5 9 8 0)
printf '(0.000000) vcan0 %s\n(0.100000) vcan0 %s\n(0.200000) vcan0 %s\n' "$c8" "$c8" "$c5" > /tmp/play.log
canplayer -I /tmp/play.log
sleep 1
# SET_RATES (applied in any state): fast toolface off, survey 100 ms, health 1 s
send 0 10 5 0 100 1
sleep 0.5
n_rates=$(wc -l < /tmp/cap.log); sleep 1.5
tail -n +"$((n_rates + 1))" /tmp/cap.log > /tmp/after_rates.log
stop "$probe"; sleep 0.3; stop "$dump"
cat /tmp/probe.out /tmp/probe.err
mwd-decode --candump /tmp/cap.log --format jsonl > /tmp/dec.jsonl
grep MWD_CommandAck /tmp/dec.jsonl | sed 's/.*"AckCommandCode":\([0-9]*\).*"AckResult":\([0-9]*\).*/\1:\2/' > /tmp/acks.txt
grep MWD_CommandAck /tmp/dec.jsonl | head -3
acks=$(tr '\n' ' ' < /tmp/acks.txt)
echo "acks (command:result): $acks"
# expected: 8:0 2:0 8:0 2:3 8:4 ?:5 42:1 6:2 6:7 5:0
check "acks = SET_MODE ok, SET_METHOD ok, SET_MODE ok, UNSAFE_STATE, BAD_CRC, BAD_LENGTH, UNKNOWN_COMMAND, REQUEST_SURVEY OUT_OF_RANGE (no survey kept), REPEATED, SET_RATES ok" \
    [ "$(awk -F: '{ printf "%s ", $2 }' /tmp/acks.txt)" = "0 0 0 3 4 5 1 2 7 0 " ]
check "the probe took no survey (what makes REQUEST_SURVEY OUT_OF_RANGE)" [ "$(val surveys /tmp/probe.out)" = 0 ]
check "no ack for the command to node 5 (10 acks in all)" [ "$(wc -l < /tmp/acks.txt)" = 10 ]
mwd-decode --candump /tmp/after_rates.log --format jsonl > /tmp/after_rates.jsonl
n_fast=$(grep -c MWD_FastToolface /tmp/after_rates.jsonl); n_survey=$(grep -c MWD_StreamAngles /tmp/after_rates.jsonl)
echo "after SET_RATES: $n_fast fast toolface, $n_survey survey frames"
check "SET_RATES applied: no fast toolface after it, surveys go on" [ "$n_fast" = 0 -a "$n_survey" -gt 5 ]
check "telemetry stopped while IDLE (no frame in 1 s)" [ "$lines_idle0" = "$lines_idle1" ]
check "telemetry back after SET_MODE SAMPLING" [ "$lines_s1" -gt "$lines_s0" ]
check "probe state after the rejected commands: method none, SAMPLING" \
    [ "$(val method /tmp/probe.out)/$(val state /tmp/probe.out)" = none/SAMPLING ]
check "probe counted 10 commands, 10 acks, 1 CRC error, 4 applied" \
    [ "$(val commands /tmp/probe.out)/$(val acks /tmp/probe.out)/$(val rx_crc_errors /tmp/probe.out)/$(val applied /tmp/probe.out)" = 10/10/1/4 ]
check "probe lost nothing meanwhile" [ "$(val lost_by_seq /tmp/probe.out)/$(val dropped_conversions /tmp/probe.out)/$(val overruns /tmp/probe.out)" = 0/0/0 ]
finish
