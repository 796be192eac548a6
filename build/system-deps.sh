#!/usr/bin/env bash
# Debian packages the tests need beyond the Rust toolchain, gcc and Python: nm (binutils),
# valgrind (memcheck of the FFI suite) and libclang with clang's built-in headers (bindgen, for
# the fmi crate used as an importer). Each is detected by what its consumer loads, installed
# when missing (as root, with apt-get), and checked again afterwards; otherwise the script names
# the package and fails.
set -euo pipefail

# bindgen (clang-sys) loads libclang.so, libclang-<N>.so or a suffix-versioned libclang.so.<N> /
# libclang-<N>.so.<N>, never libclang-cpp (the C++ API library, shipped by other packages), and
# parses with clang's resource headers (stddef.h), which only libclang-common-<N>-dev ships.
libclang_present() {
  local dirs=(/usr/lib/llvm-*/lib /usr/lib/x86_64-linux-gnu)
  if command -v llvm-config >/dev/null; then dirs=("$(llvm-config --libdir)" "${dirs[@]}"); fi
  local lib=""
  for d in "${dirs[@]}"; do
    for f in "$d"/libclang.so "$d"/libclang.so.* "$d"/libclang-[0-9]*.so "$d"/libclang-[0-9]*.so.*; do
      [ -e "$f" ] && { lib="$f"; break 2; }
    done
  done
  [ -n "$lib" ] && compgen -G "/usr/lib/llvm-*/lib/clang/*/include/stddef.h" >/dev/null
}

missing() {
  command -v nm >/dev/null || echo binutils
  command -v valgrind >/dev/null || echo valgrind
  libclang_present || echo libclang-dev
}

mapfile -t need < <(missing)
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "installing ${need[*]}" >&2
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
  mapfile -t still < <(missing)
  if [ ${#still[@]} -ne 0 ]; then
    echo "still missing after apt-get install: ${still[*]}" >&2
    exit 1
  fi
else
  echo "missing Debian packages: ${need[*]} (sudo apt-get install ${need[*]})" >&2
  exit 1
fi
