#!/usr/bin/env bash
# Packs our non-torch dependencies for an offline GPU host into parts (.devsite/p0, p1, ...), one per
# transfer: the pinned wheels (downloaded here for CPython 3.12 on x86-64 Linux), unpacked, without
# Warp's CPU compiler (warp-clang.so; the GPU run never builds CPU kernels), MuJoCo's Studio GUI and
# Filament renderer (the host renders offscreen through EGL), examples and tests, and xz-compressed at
# -9e (~88 MB against ~185 MB of wheels). A transfer carries the working tree and one part within
# 64 MiB, so each part is as big as the tracked tree (and, in the first transfer, the saved Warp kernel
# cache) leaves room for.
#   bash tools/offline_gpu/stage_gpu_site.sh      # in the project root; prints the commands of the calls
# With SITE=learning, only what the learning code needs (rsl-rl, tensordict and theirs: no simulator),
# one small archive .devsite/learn/site.tar.xz that a single call carries and unpacks, for the benchmarks
# that run without MuJoCo Warp (benchmarks/bench_dagger_update.py).
set -euo pipefail
LEARNING=(rsl-rl-lib==5.5.1 tensordict==0.15.7 orjson pyvers importlib_metadata zipp cloudpickle GitPython gitdb smmap)
PINS=(mujoco==3.17.0 mujoco-warp==3.17.0 warp-lang==1.19.0 trimesh==5.2.4 etils glfw pyopengl importlib_resources
      "${LEARNING[@]}")
platforms=()
for tag in manylinux_2_17 manylinux2014 manylinux_2_24 manylinux_2_27 manylinux_2_28 manylinux_2_31 \
           manylinux_2_34 manylinux_2_35 manylinux1; do platforms+=(--platform "${tag}_x86_64"); done
download() {  # download DIR PIN...: the wheels for the GPU host's CPython 3.12 on x86-64 Linux
  local dir=$1 && shift
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
    "${platforms[@]}" -d "$dir" "$@"
}
if [ "${SITE:-all}" = learning ]; then
  download .devwheels/learning "${LEARNING[@]}"
  tmp=$(mktemp -d) && mkdir -p "$tmp/site" .devsite/learn
  for wheel in .devwheels/learning/*.whl; do unzip -q -o "$wheel" -d "$tmp/site"; done
  tar cf - -C "$tmp" site | xz -T0 -9e > .devsite/learn/site.tar.xz && rm -rf "$tmp"
  echo "one call, carry .devsite/learn:  tar xJf .devsite/learn/site.tar.xz -C \$HOME && export PYTHONPATH=\$PWD:\$HOME/site"
  exit 0
fi
if ! ls .devwheels/*.whl > /dev/null 2>&1; then
  download .devwheels "${PINS[@]}"
fi
tmp=$(mktemp -d) && trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/wheels" "$tmp/site"
cp .devwheels/*.whl "$tmp/wheels/"
for wheel in "$tmp"/wheels/*.whl; do unzip -q -o "$wheel" -d "$tmp/site"; done
rm -rf "$tmp/site/warp/bin/warp-clang.so" "$tmp/site/warp/examples" "$tmp/site/warp/tests" \
  "$tmp/site/mujoco/experimental" "$tmp/site/mujoco/"_render_filament.*.so "$tmp/site/mujoco/testdata" \
  "$tmp/site/mujoco/"*_test.py
tar cf - -C "$tmp" site | xz -T0 -9e > "$tmp/site.tar.xz"
sum=$(sha256sum "$tmp/site.tar.xz" | cut -d' ' -f1)
tree=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
cache=$(stat -c %s .devsite/wc/warpcache.tar.xz 2>/dev/null || echo 0)  # tools/offline_gpu/warp_cache.sh, carried by call 1
room=$((64 * 1024 * 1024 - tree - 2 * 1024 * 1024))  # 2 MiB for files not yet committed
[ "$room" -gt $((8 * 1024 * 1024)) ] || { echo "the tracked tree ($tree B) leaves too little room per call"; exit 1; }
first=$((room - cache))  # call 1 also carries the kernel cache, or, where that leaves under 8 MiB, goes first alone
cache_alone=0
if [ "$first" -le $((8 * 1024 * 1024)) ]; then cache_alone=1 first=$room; fi
size=$(stat -c %s "$tmp/site.tar.xz")
rm -rf .devsite/p* && mkdir -p .devsite/p0  # the kernel cache in .devsite/wc stays
head -c "$first" "$tmp/site.tar.xz" > .devsite/p0/part.0
parts=1
if [ "$size" -gt "$first" ]; then
  tail -c +$((first + 1)) "$tmp/site.tar.xz" | split -b "$room" -d -a 1 --numeric-suffixes=1 - .devsite/part.
  for part in .devsite/part.*; do i=${part##*.}; mkdir -p ".devsite/p$i" && mv "$part" ".devsite/p$i/"; parts=$((i + 1)); done
fi
rm -rf "$tmp"
last=$((parts - 1))
[ "$cache_alone" -eq 0 ] || echo "call 1, carry .devsite/wc:  bash tools/offline_gpu/warp_cache.sh load"
for ((i = 0; i < parts; i++)); do
  carry=".devsite/p$i" cmd="mkdir -p \$HOME/ds && cp .devsite/p$i/part.$i \$HOME/ds/"
  if [ "$i" -eq 0 ] && [ "$cache" -gt 0 ] && [ "$cache_alone" -eq 0 ]; then
    carry+=" .devsite/wc" cmd+=" && bash tools/offline_gpu/warp_cache.sh load"
  fi
  [ "$i" -eq "$last" ] && cmd+=" && cat \$HOME/ds/part.* | sha256sum | grep -q $sum && cat \$HOME/ds/part.* | xz -d | tar xf - -C \$HOME && touch \$HOME/site/.staged"
  echo "call $((i + 1 + cache_alone)), carry $carry:  $cmd"
done
echo "every command after:        source tools/offline_gpu/gpu_host_env.sh"
