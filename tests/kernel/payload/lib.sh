# Helpers of the kernel test payloads (sourced by each payload script; sh = dash in the VM).
fails=0
checks=0
pass() { checks=$((checks + 1)); echo "KERNEL PASS: $*"; }
fail() { checks=$((checks + 1)); fails=$((fails + 1)); echo "KERNEL FAIL: $*"; }
# check DESCRIPTION CONDITION...: runs the condition (a test(1) expression or command)
check() { d=$1; shift; if "$@"; then pass "$d"; else fail "$d"; fi; }
# val KEY FILE: the value of KEY=... in mwd-probe-linux's exit counters
val() { grep -o "[ :]$1=[^ ]*" "$2" | head -1 | cut -d= -f2; }
# wait until N receivers (sockets) are bound on IFACE (candump, mwd-decode, the probe), at most
# 10 s. Counted over every receive list, by socket (the userdata column): a socket without filters
# is in rcvlist_all, the probe's (an EFF filter and an error mask) in rcvlist_eff and rcvlist_err.
n_rcv() {
    cat /proc/net/can/rcvlist_* 2>/dev/null \
        | awk -v d="$1" '$1 == d && NF >= 7 && $2 ~ /^[0-9A-Fa-f]+$/ { if (!s[$5]++) n++ } END { print n + 0 }'
}
wait_rcv() {
    n=0
    while [ "$(n_rcv "$1")" -lt "$2" ] && [ $n -lt 100 ]; do
        sleep 0.1; n=$((n + 1))
    done
    [ $n -lt 100 ] || echo "wait_rcv: fewer than $2 receivers on $1 after 10 s"
}
# stop PID with SIGTERM and wait for it (at most 20 s)
stop() {
    kill -TERM "$1" 2>/dev/null
    n=0
    while kill -0 "$1" 2>/dev/null && [ $n -lt 200 ]; do sleep 0.1; n=$((n + 1)); done
    wait "$1" 2>/dev/null
}
# count_id ID FILE: frames of a candump -L log with that id (8 hex digits)
count_id() { grep -c " [^ ]* $1#" "$2" || true; }
finish() {
    echo "KERNEL SUMMARY: $((checks - fails))/$checks checks passed"
    [ "$checks" -gt 0 ] && [ "$fails" -eq 0 ]
    exit $?
}
PATH=/payload:$PATH
export PATH
