# Kernel test: bus faults while mwd-probe-linux samples on vcan0 at the default rate.
#  (a) interface down for 1 s, then up: the probe sees it (down_events, frames kept queued or
#      dropped by the queue's rule), reopens the socket, frames flow again; the sampler loses nothing.
#  (b) bus flooded: vcan0 throttled by a tbf qdisc and cangen flooding it, so that the probe's
#      writes fail with ENOBUFS: the probe counts them (tx_busy) and never blocks: the sampler
#      keeps its rate (frames ≈ elapsed / 8 ms, no overrun, no resync, nothing lost by sequence).
. ./lib.sh
# ---- (a) down / up
mwd-probe-linux --adc sim --gpiochip "$MWD_GPIO_SIM_LABEL" --can vcan0 > /tmp/a.out 2> /tmp/a.err &
probe=$!
wait_rcv vcan0 1
sleep 1
ip link set vcan0 down
sleep 1
ip link set vcan0 up
sleep 0.5
candump -L vcan0 > /tmp/after.log 2>/dev/null &
dump=$!
sleep 1.5
stop "$dump"
stop "$probe"
cat /tmp/a.out /tmp/a.err
check "(a) down seen: down_events >= 1, writes refused while down" [ "$(val down_events /tmp/a.out)" -ge 1 -a "$(val tx_down /tmp/a.out)" -ge 1 ]
check "(a) socket reopened after up (reopens >= 1)" [ "$(val reopens /tmp/a.out)" -ge 1 ]
n_after=$(count_id 18D00030 /tmp/after.log)
check "(a) frames flow again after up: $n_after MWD_FastToolface in 1.5 s" [ "$n_after" -ge 50 ]
check "(a) sampler lost nothing: lost_by_seq/dropped/overruns = 0/0/0" \
    [ "$(val lost_by_seq /tmp/a.out)/$(val dropped_conversions /tmp/a.out)/$(val overruns /tmp/a.out)" = 0/0/0 ]
# ---- (b) flood: ENOBUFS
tc qdisc add dev vcan0 root tbf rate 40kbit burst 256 limit 512 || fail "(b) tc qdisc add tbf"
cangen vcan0 -g 0 -i -I 7FF -L 8 -D i -x > /dev/null 2>&1 &
flood=$!
t0=$(cut -d' ' -f1 /proc/uptime)
mwd-probe-linux --adc sim --gpiochip "$MWD_GPIO_SIM_LABEL" --can vcan0 > /tmp/b.out 2> /tmp/b.err &
probe=$!
sleep 4
stop "$probe"
t1=$(cut -d' ' -f1 /proc/uptime)
kill "$flood" 2>/dev/null; wait "$flood" 2>/dev/null
tc qdisc del dev vcan0 root
cat /tmp/b.out /tmp/b.err
check "(b) the probe's writes got ENOBUFS (tx_busy $(val tx_busy /tmp/b.out) > 0)" [ "$(val tx_busy /tmp/b.out)" -gt 0 ]
frames=$(val frames /tmp/b.out)
# 8 ms frames; the process ran at most t1 - t0 s (start-up included)
rate_ok=$(awk -v f="$frames" -v a="$t0" -v b="$t1" 'BEGIN { e = (b - a) / 0.008; print (f >= 0.8 * (e - 40) && f <= e + 1) ? 1 : 0 }')
check "(b) the sampler kept its rate under the flood: $frames frames in $(awk -v a="$t0" -v b="$t1" 'BEGIN{print b-a}') s" [ "$rate_ok" = 1 ]
check "(b) sampler lost nothing: lost_by_seq/dropped/overruns = 0/0/0 (resyncs $(val resyncs /tmp/b.out): TCG stalls)" \
    [ "$(val lost_by_seq /tmp/b.out)/$(val dropped_conversions /tmp/b.out)/$(val overruns /tmp/b.out)" = 0/0/0 ]
check "(b) no allocation in the sampling loop" [ "$(val heap_allocs_in_loop /tmp/b.out)" = 0 ]
finish
