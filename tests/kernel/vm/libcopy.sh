# shellcheck shell=bash
# Helpers (sourced by build_vm.sh and run_in_vm.sh): copy ELF files with the
# shared libraries they need, via ldd, to the same absolute paths under a root.

is_elf() { [ -f "$1" ] && [ "$(head -c 4 "$1" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = "7f454c46" ]; }

# copy_libs ELF ROOT: the dynamic loader and every library ldd resolves for ELF.
copy_libs() {
    local elf=$1 root=$2 lib
    is_elf "$elf" || return 0
    # "libx.so => /path (0x..)", "/lib64/ld-linux-x86-64.so.2 (0x..)"; skip vdso,
    # "not a dynamic executable" (static) and unresolved "=> not found".
    if ldd "$elf" 2>/dev/null | grep -q 'not found'; then
        echo "warning: unresolved libraries for $elf:" >&2
        ldd "$elf" | grep 'not found' >&2
    fi
    for lib in $(ldd "$elf" 2>/dev/null | awk '
        $2 == "=>" && $3 ~ /^\// { print $3 }
        $1 ~ /^\// { print $1 }'); do
        [ -e "$root$lib" ] && continue
        mkdir -p "$root$(dirname "$lib")"
        cp -L "$lib" "$root$lib"
    done
}

# copy_with_libs FILE ROOT: FILE itself (to ROOT/FILE) plus its libraries.
copy_with_libs() {
    local f=$1 root=$2
    mkdir -p "$root$(dirname "$f")"
    cp -L "$f" "$root$f"
    copy_libs "$f" "$root"
}
