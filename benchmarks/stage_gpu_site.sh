#!/usr/bin/env bash
# Packs our non-torch dependencies for the offline GPU host into two ~50 MB parts (.devsite/p0, p1),
# one per device call: the wheels that ../shared/device/stage_wheels.sh stages, unpacked, without
# Warp's CPU compiler (warp-clang.so; the GPU run never builds CPU kernels), examples and tests, and
# xz-compressed (~100 MB against ~185 MB of wheels, so two transfers instead of three).
#   bash benchmarks/stage_gpu_site.sh      # in the project root; prints the commands of the two calls
set -euo pipefail
[ -d .devwheels ] || bash ../shared/device/stage_wheels.sh
tmp=$(mktemp -d)
mkdir -p "$tmp/wheels" "$tmp/site"
cat .devwheels/p*/part.* | tar xf - -C "$tmp/wheels"
for wheel in "$tmp"/wheels/*.whl; do unzip -q -o "$wheel" -d "$tmp/site"; done
rm -rf "$tmp/site/warp/bin/warp-clang.so" "$tmp/site/warp/examples" "$tmp/site/warp/tests"
touch "$tmp/site/.staged"
tar cf - -C "$tmp" site | xz -T0 -6 > "$tmp/site.tar.xz"
sum=$(sha256sum "$tmp/site.tar.xz" | cut -d' ' -f1)
rm -rf .devsite && mkdir -p .devsite/p0 .devsite/p1
split -n 2 -d -a 1 "$tmp/site.tar.xz" .devsite/part.
mv .devsite/part.0 .devsite/p0/ && mv .devsite/part.1 .devsite/p1/
rm -rf "$tmp"
echo "call 1, carry .devsite/p0:  mkdir -p \$HOME/ds && cp .devsite/p0/part.0 \$HOME/ds/"
echo "call 2, carry .devsite/p1:  cp .devsite/p1/part.1 \$HOME/ds/ && cat \$HOME/ds/part.* | sha256sum | grep -q $sum && cat \$HOME/ds/part.* | xz -d | tar xf - -C \$HOME"
echo "every command after:        test -f \$HOME/site/.staged || exit 3; export PYTHONPATH=\$PWD:\$HOME/site:\$PYTHONPATH WARP_CACHE_PATH=\$HOME/warpcache"
