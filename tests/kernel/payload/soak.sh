# Soak: mwd-probe-linux at the default rate (1 ms slots, variant 1, auto) on vcan0 for
# soak_seconds (default 600), candump capturing. Zero frames lost (sampler sequence and the E2E
# rolling counters of the capture), memory flat (RSS after warm-up vs at the end).
. ./lib.sh
secs=$(cat soak_seconds 2>/dev/null || echo 600)
candump -L vcan0 > /tmp/cap.log 2>/dev/null &
dump=$!
wait_rcv vcan0 1
mwd-probe-linux --adc sim --gpiochip "$MWD_GPIO_SIM_LABEL" --can vcan0 > /tmp/p.out 2> /tmp/p.err &
probe=$!
sleep "$secs"
ps_rss=$(grep VmRSS /proc/$probe/status)
stop "$probe"; sleep 0.3; stop "$dump"
cat /tmp/p.out /tmp/p.err
echo "soak: $secs s, $ps_rss"
mwd-decode --candump /tmp/cap.log --format none --stats 2> /tmp/stats.txt
cat /tmp/stats.txt
check "soak: sampler lost nothing (lost_by_seq/dropped/overruns 0/0/0)" \
    [ "$(val lost_by_seq /tmp/p.out)/$(val dropped_conversions /tmp/p.out)/$(val overruns /tmp/p.out)" = 0/0/0 ]
check "soak: no CAN frame lost (E2E counters) or dropped" grep -q "lost (by counter) 0, duplicated 0, corrupt 0" /tmp/stats.txt
check "soak: tx_dropped 0" [ "$(val tx_dropped /tmp/p.out)" = 0 ]
check "soak: RSS flat (warm $(val rss_kb_warm /tmp/p.out) kB, end $(val rss_kb_end /tmp/p.out) kB)" \
    [ "$(val rss_kb_end /tmp/p.out)" -le "$(( $(val rss_kb_warm /tmp/p.out) + 64 ))" ]
check "soak: no allocation in the sampling loop" [ "$(val heap_allocs_in_loop /tmp/p.out)" = 0 ]
finish
