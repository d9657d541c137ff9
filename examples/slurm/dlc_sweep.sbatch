#!/bin/bash
#SBATCH --job-name=dlc-sweep
#SBATCH --array=1-16
#SBATCH --cpus-per-task=2
# One shard of a lane-change sweep per array task. From the project folder:
#   sbatch examples/slurm/dlc_sweep.sbatch
#   blocksim sweep-merge out/big/shard-* --out out/big/merged
# SPEEDS, LENGTHS, OUT and BLOCKSIM change the grid, the folder and the binary.
set -euo pipefail
speeds=${SPEEDS:-$(seq -s, 30 1 80)}
lengths=${LENGTHS:-34.29,30,27,25}
out=${OUT:-out/big}
"${BLOCKSIM:-blocksim}" sweep diagrams/dlc.yaml --set "speed_kmh=$speeds" \
  --set "lane_change_length=$lengths" --variant suspension=passive,mr --log none \
  --jobs "$SLURM_CPUS_PER_TASK" --no-progress \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --out "$out/shard-$SLURM_ARRAY_TASK_ID"
