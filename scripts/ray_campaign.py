#!/usr/bin/env python3
"""Run a glovetwin campaign's shards as Ray tasks across a cluster's nodes.

    python3 scripts/ray_campaign.py MANIFEST --out RESULTS --shards N [--address auto]
                                    [--binary glovetwin] [--jobs 1] [--retries 3]

Each shard is one Ray task that runs `glovetwin campaign run MANIFEST --shard I/N --out
RESULTS` on whichever node Ray places it; RESULTS must be a directory every node sees (a
shared filesystem, as on a Slurm or Kubernetes cluster). A task whose node dies is retried
elsewhere by Ray (up to --retries), and the rerun skips the trials the dead node already wrote:
`campaign run` writes one synced line per finished trial, so nothing written is lost and
nothing is counted twice. The glovetwin process dies with its Ray worker (PR_SET_PDEATHSIG),
so a lost node leaves no orphan appending to the shard's file.

Progress goes to standard output, a line per finished shard; the exit status is 0 when every
shard finished. Each attempt is logged in RESULTS/attempts.log (`shard node pid`), so where the
work went can be checked afterwards.
"""

import argparse
import ctypes
import json
import os
import signal
import subprocess
import sys
import time

try:
    import ray
except ImportError:
    sys.exit("ray is missing: python3 -m pip install 'ray==2.61.0'")

PR_SET_PDEATHSIG = 1


def die_with_parent():
    """Runs in the child before exec: SIGKILL it when its parent (the Ray worker) dies."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


@ray.remote(max_retries=3, retry_exceptions=False)
def run_shard(binary, manifest, out, index, count, jobs):
    node = ray.get_runtime_context().get_node_id()
    with open(os.path.join(out, "attempts.log"), "a", encoding="utf-8") as log:
        log.write(f"{index} {node} {os.getpid()}\n")
    cmd = [binary, "campaign", "run", manifest, "--shard", f"{index}/{count}",
           "--out", out, "--jobs", str(jobs), "--quiet", "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=die_with_parent)
    if p.returncode != 0:
        raise RuntimeError(f"shard {index}/{count} on {node}: exit {p.returncode}: {p.stderr.strip()}")
    return {"shard": index, "node": node, "summary": json.loads(p.stdout)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("manifest")
    ap.add_argument("--out", required=True, help="results directory, seen by every node")
    ap.add_argument("--shards", type=int, required=True)
    ap.add_argument("--address", default="auto", help="the Ray cluster (default: the one running here)")
    ap.add_argument("--binary", default="glovetwin", help="the glovetwin binary on every node")
    ap.add_argument("--jobs", type=int, default=1, help="cores per shard task (its Ray num_cpus)")
    ap.add_argument("--retries", type=int, default=3, help="reruns of a shard whose node died")
    ap.add_argument("--summary", help="write the shards' summaries (JSON) here")
    args = ap.parse_args()
    if args.shards < 1 or args.jobs < 1:
        sys.exit("--shards and --jobs must be at least 1")
    manifest, out = os.path.abspath(args.manifest), os.path.abspath(args.out)
    if not os.path.isfile(manifest):
        sys.exit(f"no manifest at {manifest}")
    os.makedirs(out, exist_ok=True)
    ray.init(address=args.address, log_to_driver=False)
    task = run_shard.options(num_cpus=args.jobs, max_retries=args.retries)
    pending = {task.remote(args.binary, manifest, out, i, args.shards, args.jobs): i
               for i in range(args.shards)}
    started, finished, failed = time.monotonic(), [], []
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            index = pending.pop(ref)
            try:
                r = ray.get(ref)
            except Exception as e:  # the shard failed after its retries: report, go on
                failed.append({"shard": index, "error": str(e)})
                print(f"shard {index}/{args.shards} FAILED: {e}", flush=True)
                continue
            s = r["summary"]
            finished.append(r)
            print(f"shard {index}/{args.shards} done on node {r['node'][:12]}: {s['ran']} run, "
                  f"{s['already_done']} already done, {s['succeeded']} grasped "
                  f"({len(finished)}/{args.shards} shards, {time.monotonic() - started:.1f} s)",
                  flush=True)
    if args.summary:
        with open(args.summary, "w", encoding="utf-8") as f:
            json.dump({"finished": finished, "failed": failed}, f, indent=1)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
