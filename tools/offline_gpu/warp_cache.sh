#!/usr/bin/env bash
# Carry the GPU host's Warp kernel cache between sessions, so a fresh machine skips its ~150 s compile.
#   on the GPU host, at the end of a session's last call:  bash tools/offline_gpu/warp_cache.sh save
#     → $OUT/warpcache.tar.xz (≤ 16 MiB, what the device tool brings back); here, copy it to .devsite/wc/
#   in the first call of a later session, carrying .devsite/wc:  bash tools/offline_gpu/warp_cache.sh load
# Warp names each cached module by a hash of its source and options, and its binary by the GPU's
# architecture, so an entry from older code is never looked up; an H100's cache should serve an H200
# (both sm_90), which is not yet checked here.
set -euo pipefail
cache=$HOME/warpcache  # WARP_CACHE_PATH in gpu_host_env.sh
case ${1:-} in
  save)
    tar cf - -C "$HOME" warpcache | xz -T0 -6 > "$OUT/warpcache.tar.xz"
    size=$(stat -c %s "$OUT/warpcache.tar.xz")
    if [ "$size" -gt $((16 * 1024 * 1024)) ]; then rm "$OUT/warpcache.tar.xz"; echo "kernel cache too big to bring back ($size B)"
    else echo "kernel cache: $OUT/warpcache.tar.xz ($size B, $(du -sh "$cache" | cut -f1) unpacked)"; fi ;;
  load)
    mkdir -p "$cache" && xz -d < .devsite/wc/warpcache.tar.xz | tar xf - -C "$HOME"
    echo "kernel cache: $(du -sh "$cache" | cut -f1) in $cache" ;;
  *) echo "usage: $0 save|load" >&2; exit 2 ;;
esac
