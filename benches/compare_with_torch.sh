#!/usr/bin/env bash
# Runs the Burn criterion benches and benches/sac_v1_torch.py (the PyTorch reference) alternately
# (A/B), with the same thread count, and prints per-agent updates/s of each run. The machine is
# shared: compare medians of several rounds, not single runs.
#
# Usage: benches/compare_with_torch.sh [threads=1] [rounds=3] [sizes="paper small"]
set -euo pipefail
cd "$(dirname "$0")/.."
threads="${1:-1}"
rounds="${2:-3}"
sizes="${3:-paper small}"
torch_bench="${TORCH_BENCH:-benches/sac_v1_torch.py}"
export RAYON_NUM_THREADS="$threads" OMP_NUM_THREADS="$threads"
bin=$(cargo bench -p dual-arm-sac --bench sac --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\)).*/\1/p')
for round in $(seq "$rounds"); do
  for size in $sizes; do
    iters=$([ "$size" = paper ] && echo 20 || echo 100)
    python3 "$torch_bench" --threads "$threads" --config "$size" --agents 1 --iters "$iters" \
      --warmup 5 --infer-iters 300 |
      python3 -c "import json,sys; d=json.load(sys.stdin); print('round $round torch $size: %.2f updates/s, batch-1 mean action %.0f us' % (d['agent_updates_per_s'], d['infer_b1_mean_median_us']))"
    "$bin" --bench "^sac_update/$size/flex\$" 2>&1 |
      python3 -c "
import re, sys
found = [re.search(r'time:\s+\[\S+ \S+ ([0-9.]+) (ms|µs|s) ', l) for l in sys.stdin]
m = next(f for f in found if f)
sec = float(m.group(1)) * {'s': 1.0, 'ms': 1e-3, 'µs': 1e-6}[m.group(2)]
print('round $round burn  $size: %.2f updates/s' % (1.0 / sec))
"
  done
done
