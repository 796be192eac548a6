#!/usr/bin/env bash
# Sets up the cross toolchains of the FMUs' other platforms in the build tree (cached; a second
# run only checks that they still work):
#   * Debian 12's rustc-web, cargo-web and rust-web-src $RUST_UPSTREAM (bookworm-security), with
#     the libraries they need that the system lacks (libLLVM, libgit2, ...), downloaded with apt
#     and unpacked with dpkg -x into $dir/root -- nothing of Rust is installed system-wide.
#     rustup's compiler cannot be used: -Zbuild-std needs the std sources of exactly the
#     compiler's version, and rustup cannot download targets here. One compiler serves every
#     target.
#   * per target, its linker from Debian's packages, and with --run what runs its programs here:
#       windows  x86_64-pc-windows-gnu      gcc-mingw-w64-x86-64          (--run: wine64)
#       aarch64  aarch64-unknown-linux-gnu  gcc-aarch64-linux-gnu,        (--run: qemu-user)
#                                           libc6-dev-arm64-cross
#     installed with apt-get (root needed only when they are missing).
# Writes wrappers $dir/bin/{cargo,rustc,rustdoc}: $dir/bin/cargo is Debian's cargo with
# RUSTC/RUSTDOC pointing at the unpacked 1.96, RUSTC_BOOTSTRAP=1 (for -Zbuild-std) and each
# target's linker set, e.g.
#   target/cross-toolchain/bin/cargo build --release -Zbuild-std=std,panic_abort \
#       --target aarch64-unknown-linux-gnu --target-dir target/aarch64 -p aero-fmu
# Usage: build/cross-toolchain.sh [--run] TARGET...   (TARGET: windows, aarch64)
# Fails, naming the package, when anything cannot be set up.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="${AERO_CROSS_TOOLCHAIN:-$root/target/cross-toolchain}"
RUST_UPSTREAM=1.96.0
run=0
targets=()
for a in "$@"; do
    case "$a" in
        --run) run=1 ;;
        windows | aarch64) targets+=("$a") ;;
        *) echo "cross-toolchain.sh: unknown argument $a (usage: build/cross-toolchain.sh [--run] windows|aarch64...)" >&2; exit 2 ;;
    esac
done
((${#targets[@]})) || { echo "cross-toolchain.sh: name a target (windows, aarch64)" >&2; exit 2; }
log() { echo "cross-toolchain: $*" >&2; }
die() { log "ERROR: $*"; exit 1; }
installed() { [[ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" == "install ok installed" ]]; }
updated=0
apt_update_once() { if ((!updated)); then log "apt-get update"; apt-get update -q >/dev/null || die "apt-get update failed"; updated=1; fi; }
export DEBIAN_FRONTEND=noninteractive

# --- 1. system packages: each target's linker, and what runs its programs ------------------------
# "package:file it must provide" for each target; the runner's only with --run.
system=()
for t in "${targets[@]}"; do
    case "$t" in
        windows) system+=(gcc-mingw-w64-x86-64:/usr/bin/x86_64-w64-mingw32-gcc)
                 ((run)) && system+=(wine64:/usr/lib/wine/wine64) ;;
        aarch64) system+=(gcc-aarch64-linux-gnu:/usr/bin/aarch64-linux-gnu-gcc
                          libc6-dev-arm64-cross:/usr/aarch64-linux-gnu/lib/libc.so)
                 ((run)) && system+=(qemu-user:/usr/bin/qemu-aarch64) ;;
    esac
done
missing=()
for p in "${system[@]}"; do installed "${p%%:*}" || missing+=("${p%%:*}"); done
if ((${#missing[@]})); then
    [[ $(id -u) == 0 ]] || die "Debian packages ${missing[*]} are missing and installing them needs root (apt-get install ${missing[*]})"
    apt_update_once
    log "apt-get install ${missing[*]}"
    apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null || die "apt-get install ${missing[*]} failed"
fi
for p in "${system[@]}"; do
    [[ -e ${p#*:} ]] || die "${p#*:} not found after installing ${p%%:*}"
done

# --- 2. Rust 1.96 with its std sources, unpacked into $dir ----------------------------------
works() {
    [[ -f "$dir/stamp" ]] && [[ "$(head -n1 "$dir/stamp")" == "rust-web $RUST_UPSTREAM"* ]] || return 1
    "$dir/bin/rustc" -V 2>/dev/null | grep -q "^rustc $RUST_UPSTREAM " || return 1
    "$dir/bin/cargo" -V 2>/dev/null | grep -q "^cargo $RUST_UPSTREAM " || return 1
    [[ -f "$dir/root/usr/lib/rustlib/src/rust/library/Cargo.lock" ]] || return 1
}
if works; then
    log "cached: $(head -n1 "$dir/stamp") in $dir"
    exit 0
fi

# The newest Debian revision of $RUST_UPSTREAM (the security archive replaces revisions).
pick_version() { apt-cache madison rustc-web 2>/dev/null | awk -v u="$RUST_UPSTREAM" '{ if (index($3, u "+") == 1) print $3 }' | head -n1; }
version="$(pick_version)"
if [[ -z $version ]]; then
    [[ $(id -u) == 0 ]] && apt_update_once && version="$(pick_version)"
fi
[[ -n $version ]] || die "no rustc-web $RUST_UPSTREAM in the apt lists (bookworm-security); apt-cache madison rustc-web shows: $(apt-cache madison rustc-web 2>/dev/null | awk '{print $3}' | tr '\n' ' ')"
log "rustc-web, cargo-web, rust-web-src $version -> $dir"

short="${RUST_UPSTREAM%.*}"                      # 1.96: libstd-rust-web-1.96
rust=(rustc-web cargo-web rust-web-src "libstd-rust-web-$short" libstd-rust-web-dev)
debs="$dir/debs"
rm -rf "$dir/root" "$dir/root.tmp" "$dir/bin" "$dir/stamp"
mkdir -p "$debs/partial" "$dir/root.tmp" "$dir/bin"
# The five packages of the Rust toolchain, whatever is installed system-wide ...
(cd "$debs" && apt-get download -q -o APT::Sandbox::User=root "${rust[@]/%/=$version}" >/dev/null) || die "apt-get download ${rust[*]} (= $version) failed"
# ... and what they depend on that this system lacks (libLLVM-22, libgit2-1.5, ...).
if [[ $(id -u) == 0 ]]; then
    apt-get install -y -q --download-only --no-install-recommends -o APT::Sandbox::User=root \
        -o Dir::Cache::archives="$debs" rustc-web="$version" cargo-web="$version" rust-web-src="$version" >/dev/null \
        || die "apt-get install --download-only rustc-web cargo-web rust-web-src (= $version) failed"
fi
unpacked=()
for deb in "$debs"/*.deb; do
    pkg="$(dpkg-deb -f "$deb" Package)"
    ver="$(dpkg-deb -f "$deb" Version)"
    case " ${rust[*]} " in
        *" $pkg "*) [[ $ver == "$version" ]] || continue ;;   # an older revision left in the cache
        *) if installed "$pkg"; then continue; fi ;;          # never shadow a system library
    esac
    dpkg -x "$deb" "$dir/root.tmp"
    unpacked+=("$pkg=$ver")
done
mv "$dir/root.tmp" "$dir/root"

lib="$dir/root/usr/lib/x86_64-linux-gnu"
missing_libs="$(LD_LIBRARY_PATH="$lib" ldd "$dir/root/usr/bin/rustc" "$dir/root/usr/bin/cargo" "$lib"/librustc_driver-*.so 2>&1 | awk '/not found/ {print $1}' | sort -u | tr '\n' ' ')"
[[ -z $missing_libs ]] || die "the unpacked toolchain needs libraries that are neither installed nor unpacked: $missing_libs(run as root so that apt can download them)"

for tool in rustc rustdoc cargo; do
    {
        echo '#!/bin/sh'
        echo "# Debian's $tool $version unpacked by build/cross-toolchain.sh."
        echo 'd="$(cd "$(dirname "$0")/.." && pwd)"'
        echo 'export LD_LIBRARY_PATH="$d/root/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"'
        if [[ $tool == cargo ]]; then
            echo '# Use the unpacked compiler, whatever rustup or an outer cargo has set.'
            echo 'unset RUSTC_WRAPPER RUSTC_WORKSPACE_WRAPPER RUSTUP_TOOLCHAIN CARGO_BUILD_RUSTC CARGO_BUILD_RUSTDOC'
            echo 'export RUSTC="$d/bin/rustc" RUSTDOC="$d/bin/rustdoc"'
            echo 'export RUSTC_BOOTSTRAP=1   # -Zbuild-std on a stable compiler'
            echo 'export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER="${CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER:-x86_64-w64-mingw32-gcc}"'
            echo 'export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER="${CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER:-aarch64-linux-gnu-gcc}"'
        fi
        echo "exec \"\$d/root/usr/bin/$tool\" \"\$@\""
    } >"$dir/bin/$tool"
    chmod +x "$dir/bin/$tool"
done
{ echo "rust-web $version"; printf '%s\n' "${unpacked[@]}"; } >"$dir/stamp"
works || die "the unpacked toolchain does not run: $("$dir/bin/rustc" -V 2>&1 | head -n3)"
log "ready: $("$dir/bin/rustc" -V), $("$dir/bin/cargo" -V); unpacked ${#unpacked[@]} packages"
