# Sourced, not run: `source tests/platforms/wine-env.sh; wine_prefix DIR` makes DIR a wine prefix
# in which Rust-built Windows programs run, and exports the environment that selects it; then
# "$WINE" prog.exe runs one. Idempotent: wineboot only when DIR has no prefix yet, the
# stand-in rebuilt only when its source changed.
#
# The stand-in: wine 8 (Debian 12) has no bcryptprimitives.dll, whose ProcessPrng Rust's std
# imports, so a test-only one (tests/platforms/bcryptprimitives.c) goes into the prefix's
# system32 -- never into a package.
WINE=/usr/lib/wine/wine64
WINESERVER=/usr/lib/wine/wineserver64

wine_prefix() {
    local dir="$1" src
    src="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/bcryptprimitives.c"
    export WINEPREFIX="$dir" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
    [[ -x $WINE ]] || { echo "wine_prefix: $WINE not found (build/cross-toolchain.sh --run windows installs wine64)" >&2; return 1; }
    if [[ ! -f $dir/system.reg ]]; then
        mkdir -p "$dir"
        "$WINE" wineboot --init >/dev/null 2>&1
        "$WINESERVER" -w
    fi
    # Built beside the prefix, not beside the programs: the prefix's copy must be the one found.
    local dll="$dir/bcryptprimitives-standin.dll" sys="$dir/drive_c/windows/system32/bcryptprimitives.dll"
    if [[ ! -f $dll || $src -nt $dll ]]; then
        x86_64-w64-mingw32-gcc -O2 -Wall -shared -o "$dll" "$src" -ladvapi32 -s
    fi
    cmp -s "$dll" "$sys" || cp "$dll" "$sys"
}

# One wine server for the caller's whole run, stopped when the caller exits. Without it each
# wine process starts a server that lingers 3 s after its last client, and a program that
# connects while that server shuts down dies with "wine client error:0: recvmsg: Connection
# reset by peer" (seen once between two test executables of rust-tests.sh; the executable
# passed when run again).
# The server's helper processes (services.exe, winedevice.exe, ...) start with the first program
# and then live as long as the server: started here with nothing of the caller's open, or a
# `| tee` of the caller's would wait for them for ever. It sets the caller's EXIT trap (the
# scripts that call it have none of their own).
wine_server_hold() {
    "$WINESERVER" -p
    trap '"$WINESERVER" -k 2>/dev/null || true' EXIT
    "$WINE" cmd /c exit </dev/null >/dev/null 2>&1
}
