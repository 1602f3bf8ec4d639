#!/usr/bin/env bash
# Packs our non-torch dependencies for the offline GPU host into parts (.devsite/p0, p1, ...), one per
# device call: the wheels that ../shared/device/stage_wheels.sh stages, unpacked, without Warp's CPU
# compiler (warp-clang.so; the GPU run never builds CPU kernels), MuJoCo's Studio GUI and Filament
# renderer (the host renders offscreen through EGL), examples and tests, and xz-compressed at -9e
# (~88 MB against ~185 MB of wheels). A call carries the working tree and one part within 64 MiB, so
# each part is as big as the tracked tree (and, in the first call, the saved Warp kernel cache) leaves
# room for: two beside a 15 MiB tree and an 8 MiB cache.
#   bash benchmarks/stage_gpu_site.sh      # in the project root; prints the commands of the calls
set -euo pipefail
[ -d .devwheels ] || bash ../shared/device/stage_wheels.sh
tmp=$(mktemp -d)
mkdir -p "$tmp/wheels" "$tmp/site"
cat .devwheels/p*/part.* | tar xf - -C "$tmp/wheels"
for wheel in "$tmp"/wheels/*.whl; do unzip -q -o "$wheel" -d "$tmp/site"; done
rm -rf "$tmp/site/warp/bin/warp-clang.so" "$tmp/site/warp/examples" "$tmp/site/warp/tests" \
  "$tmp/site/mujoco/experimental" "$tmp/site/mujoco/"_render_filament.*.so "$tmp/site/mujoco/testdata" \
  "$tmp/site/mujoco/"*_test.py
tar cf - -C "$tmp" site | xz -T0 -9e > "$tmp/site.tar.xz"
sum=$(sha256sum "$tmp/site.tar.xz" | cut -d' ' -f1)
tree=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
cache=$(stat -c %s .devsite/wc/warpcache.tar.xz 2>/dev/null || echo 0)  # benchmarks/warp_cache.sh, carried by call 1
room=$((64 * 1024 * 1024 - tree - 2 * 1024 * 1024))  # 2 MiB for files not yet committed
first=$((room - cache))  # call 1 also carries the kernel cache
[ "$first" -gt $((8 * 1024 * 1024)) ] || { echo "the tracked tree ($tree B) leaves too little room per call"; exit 1; }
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
for ((i = 0; i < parts; i++)); do
  carry=".devsite/p$i" cmd="mkdir -p \$HOME/ds && cp .devsite/p$i/part.$i \$HOME/ds/"
  if [ "$i" -eq 0 ] && [ "$cache" -gt 0 ]; then carry+=" .devsite/wc" cmd+=" && bash benchmarks/warp_cache.sh load"; fi
  [ "$i" -eq "$last" ] && cmd+=" && cat \$HOME/ds/part.* | sha256sum | grep -q $sum && cat \$HOME/ds/part.* | xz -d | tar xf - -C \$HOME && touch \$HOME/site/.staged"
  echo "call $((i + 1)), carry $carry:  $cmd"
done
echo "every command after:        source benchmarks/gpu_host_env.sh"
