#!/usr/bin/env bash
# Sets up the x86_64-pc-windows-gnu cross toolchain in the build tree (cached; a second run only
# checks that it still works):
#   * Debian 12's rustc-web, cargo-web and rust-web-src $RUST_UPSTREAM (bookworm-security), with
#     the libraries they need that the system lacks (libLLVM, libgit2, ...), downloaded with apt
#     and unpacked with dpkg -x into $dir/root -- nothing of Rust is installed system-wide.
#     rustup's compiler cannot be used: -Zbuild-std needs the std sources of exactly the
#     compiler's version, and rustup cannot download targets here.
#   * gcc-mingw-w64-x86-64 (the linker) and, unless --no-wine, wine64 (to run the tests),
#     installed with apt-get (root needed only when they are missing).
# Writes wrappers $dir/bin/{cargo,rustc,rustdoc}: $dir/bin/cargo is Debian's cargo with
# RUSTC/RUSTDOC pointing at the unpacked 1.96, RUSTC_BOOTSTRAP=1 (for -Zbuild-std) and the
# mingw linker set for x86_64-pc-windows-gnu, e.g.
#   target/windows-toolchain/bin/cargo build --release -Zbuild-std=std,panic_abort \
#       --target x86_64-pc-windows-gnu --target-dir target/win64 -p aero-fmu
# Fails, naming what is missing, when anything cannot be set up.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="${AERO_WINDOWS_TOOLCHAIN:-$root/target/windows-toolchain}"
RUST_UPSTREAM=1.96.0
with_wine=1
for a in "$@"; do
    case "$a" in
        --no-wine) with_wine=0 ;;
        *) echo "windows-toolchain.sh: unknown option $a (options: --no-wine)" >&2; exit 2 ;;
    esac
done
log() { echo "windows-toolchain: $*" >&2; }
die() { log "ERROR: $*"; exit 1; }
installed() { [[ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" == "install ok installed" ]]; }
updated=0
apt_update_once() { if ((!updated)); then log "apt-get update"; apt-get update -q >/dev/null || die "apt-get update failed"; updated=1; fi; }
export DEBIAN_FRONTEND=noninteractive

# --- 1. system packages: the mingw linker, wine64 for the tests ---------------------------------
system=(gcc-mingw-w64-x86-64)
((with_wine)) && system+=(wine64)
missing=()
for p in "${system[@]}"; do installed "$p" || missing+=("$p"); done
if ((${#missing[@]})); then
    [[ $(id -u) == 0 ]] || die "Debian packages ${missing[*]} are missing and installing them needs root (apt-get install ${missing[*]})"
    apt_update_once
    log "apt-get install ${missing[*]}"
    apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null || die "apt-get install ${missing[*]} failed"
fi
command -v x86_64-w64-mingw32-gcc >/dev/null || die "x86_64-w64-mingw32-gcc not found after installing gcc-mingw-w64-x86-64"
if ((with_wine)); then [[ -x /usr/lib/wine/wine64 ]] || die "/usr/lib/wine/wine64 not found after installing wine64"; fi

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
        echo "# Debian's $tool $version unpacked by build/windows-toolchain.sh."
        echo 'd="$(cd "$(dirname "$0")/.." && pwd)"'
        echo 'export LD_LIBRARY_PATH="$d/root/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"'
        if [[ $tool == cargo ]]; then
            echo '# Use the unpacked compiler, whatever rustup or an outer cargo has set.'
            echo 'unset RUSTC_WRAPPER RUSTC_WORKSPACE_WRAPPER RUSTUP_TOOLCHAIN CARGO_BUILD_RUSTC CARGO_BUILD_RUSTDOC'
            echo 'export RUSTC="$d/bin/rustc" RUSTDOC="$d/bin/rustdoc"'
            echo 'export RUSTC_BOOTSTRAP=1   # -Zbuild-std on a stable compiler'
            echo 'export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER="${CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER:-x86_64-w64-mingw32-gcc}"'
        fi
        echo "exec \"\$d/root/usr/bin/$tool\" \"\$@\""
    } >"$dir/bin/$tool"
    chmod +x "$dir/bin/$tool"
done
{ echo "rust-web $version"; printf '%s\n' "${unpacked[@]}"; } >"$dir/stamp"
works || die "the unpacked toolchain does not run: $("$dir/bin/rustc" -V 2>&1 | head -n3)"
log "ready: $("$dir/bin/rustc" -V), $("$dir/bin/cargo" -V); unpacked ${#unpacked[@]} packages"
