# Helpers of the kernel test payloads (sourced by each payload script; sh = dash in the VM).
fails=0
checks=0
pass() { checks=$((checks + 1)); echo "KERNEL PASS: $*"; }
fail() { checks=$((checks + 1)); fails=$((fails + 1)); echo "KERNEL FAIL: $*"; }
# check DESCRIPTION CONDITION...: runs the condition (a test(1) expression or command)
check() { d=$1; shift; if "$@"; then pass "$d"; else fail "$d"; fi; }
# val KEY FILE: the value of KEY=... in mwd-probe-linux's exit counters
val() { grep -o "[ :]$1=[^ ]*" "$2" | head -1 | cut -d= -f2; }
# wait until N receivers are bound on IFACE (candump, mwd-decode, the probe), at most 10 s
wait_rcv() {
    n=0
    while [ "$(grep -c "^ *$1  *[0-9A-Fa-f]" /proc/net/can/rcvlist_all 2>/dev/null)" -lt "$2" ] && [ $n -lt 100 ]; do
        sleep 0.1; n=$((n + 1))
    done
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
