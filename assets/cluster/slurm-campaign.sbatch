#!/usr/bin/env bash
# A glovetwin campaign as a Slurm job array: one array task per shard, each running
# `glovetwin campaign run` on its node's cores. The shard index comes from
# SLURM_ARRAY_TASK_ID; --shards must equal the array's size (0-7: 8 shards).
#
#   glovetwin campaign plan spec.toml --out manifest.jsonl     # once, on the login node
#   sbatch assets/cluster/slurm-campaign.sbatch                # 8 shards
#   glovetwin campaign report results                          # when they are done
#
# MANIFEST and RESULTS must be on a filesystem every node sees. A pre-empted or failed task
# resubmitted (`sbatch --array=3 ...`) skips the trials its shard already wrote.
#SBATCH --job-name=glovetwin-campaign
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=glovetwin-campaign-%A_%a.log
set -euo pipefail

SHARDS=8
GLOVETWIN=${GLOVETWIN:-glovetwin}
MANIFEST=${MANIFEST:-manifest.jsonl}
RESULTS=${RESULTS:-results}

exec "$GLOVETWIN" campaign run "$MANIFEST" --shards "$SHARDS" --out "$RESULTS" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet
