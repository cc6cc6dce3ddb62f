# Kernel test: mwd-probe-linux on vcan0 at the default rate (1 ms slots, variant 1), the bus
# captured by candump and decoded live by `mwd-decode --can vcan0`. Checks: what candump saw is
# exactly what the probe says it sent (same frames, same order); no frame lost by the E2E rolling
# counters; the live decode equals the decode of the capture; the decoded toolface/inclination of
# every MWD_FastToolface equal the probe's own frames CSV (by FrameSeq, within the 0.01° step).
. ./lib.sh
candump -L vcan0 > /tmp/cap.log 2>/tmp/candump.err &
dump=$!
mwd-decode --can vcan0 --format jsonl > /tmp/live.jsonl 2>/tmp/live.err &
dec=$!
wait_rcv vcan0 2
mwd-probe-linux --adc sim --gpiochip "$MWD_GPIO_SIM_LABEL" --can vcan0 --frames 500 \
    --can-log /tmp/sent.log --frames-out /tmp/frames.csv > /tmp/probe.out 2> /tmp/probe.err; rc=$?
sleep 0.5
stop "$dump"; stop "$dec"
cat /tmp/probe.out
check "probe exit 0 (no frame or conversion lost)" [ "$rc" -eq 0 ]
sent=$(val tx_sent /tmp/probe.out)
check "probe sent frames ($sent), none dropped or refused" [ "$sent" -gt 500 -a "$(val tx_dropped /tmp/probe.out)" = 0 ]
awk '{ print $3 }' /tmp/sent.log > /tmp/sent.frames
awk '{ print $3 }' /tmp/cap.log > /tmp/cap.frames
check "candump captured $(wc -l < /tmp/cap.frames) frames = the $sent sent, identical and in order" \
    cmp -s /tmp/sent.frames /tmp/cap.frames
mwd-decode --candump /tmp/cap.log --format jsonl --stats > /tmp/file.jsonl 2> /tmp/stats.txt
cat /tmp/stats.txt
check "decode of the capture: all ok, lost (by counter) 0" \
    grep -q "lost (by counter) 0, duplicated 0, corrupt 0, unknown 0" /tmp/stats.txt
check "decode of the capture: frames = ok = $sent" grep -q "ok $sent, crc 0, length 0, counter gap 0, repeat 0" /tmp/stats.txt
# live and file decode: the same messages and signals (the timestamps and iface text differ)
strip() { sed 's/^{"t_s":[^,]*,"iface":"[^"]*",//' "$1"; }
strip /tmp/live.jsonl > /tmp/live.s; strip /tmp/file.jsonl > /tmp/file.s
check "mwd-decode --can vcan0 ($(wc -l < /tmp/live.s) lines) = decode of the capture" cmp -s /tmp/live.s /tmp/file.s
# FastToolface vs frames CSV (seq = column 10; tf = 4, inc = 2)
awk -F, 'NR == FNR { if (FNR > 1) { tf[$10] = $4; inc[$10] = $2 }; next }
  /MWD_FastToolface/ {
    match($0, /"Toolface":[-0-9.e]+/); t = substr($0, RSTART + 11, RLENGTH - 11) + 0
    match($0, /"Inclination":[-0-9.e]+/); i = substr($0, RSTART + 14, RLENGTH - 14) + 0
    match($0, /"FrameSeq":[0-9]+/); s = substr($0, RSTART + 11, RLENGTH - 11) + 0
    n++
    if (!(s in tf)) { miss++; next }
    dt = t - tf[s]; if (dt > 180) dt -= 360; if (dt < -180) dt += 360
    di = i - inc[s]
    if (dt < 0) dt = -dt; if (di < 0) di = -di
    if (dt > 0.0051 || di > 0.0051) bad++
  }
  END { printf "fast_toolface %d compared, %d off, %d without a frame\n", n, bad + 0, miss + 0
        exit !(n > 300 && bad == 0 && miss == 0) }' /tmp/frames.csv /tmp/file.jsonl > /tmp/cmp.txt; r=$?
cat /tmp/cmp.txt
check "decoded FastToolface = the probe's frames ($(cat /tmp/cmp.txt))" [ "$r" -eq 0 ]
finish
