"""Phase 1 of our refinement beside IPOPT's, seed by seed, on the same starts.

    RAYON_NUM_THREADS=1 taskset -c 0 cargo run --release --example refine_settings -- \
        --trace scenarios/offset.toml 30 phase1-start-cell default > ours.txt
    OMP_NUM_THREADS=1 taskset -c 1 python3 tools/ipopt/phase1_ipopt.py starts.json \
        scenarios/offset.toml --seeds 0-29 --out D --tag _r1
    python3 tools/ipopt/compare_phase1.py ours.txt D/ipopt1_offset_same_r1.csv

`ours.txt` is `refine_settings --trace` output: a line
`seed N refinement T ms objective J ...` per seed, then the variant's
summary line `<scenario> — <variant>: ...`. For each variant and each
IPOPT CSV (`phase1_ipopt.py`'s, columns seed, status, solve_wall_s, tf1)
this prints the two medians of the refinement's wall time, the two mean
tf1, and on how many seeds ours ends earlier or later than IPOPT's (by
more than 1e-6 s). Only the seeds both hold are compared.
"""

import csv
import re
import statistics
import sys

SEED = re.compile(r"seed (\d+) refinement ([\d.]+) ms objective (\S+)")
VARIANT = re.compile(r"\S.* — (\S+): ")


def our_variants(path):
    """[(variant, {seed: (ms, tf1)})] in the order of the file."""
    variants, seeds = [], {}
    with open(path) as f:
        for line in f:
            if m := SEED.match(line):
                seeds[int(m.group(1))] = (float(m.group(2)), float(m.group(3)))
            elif m := VARIANT.match(line):
                variants.append((m.group(1), seeds))
                seeds = {}
    return variants


def ipopt_seeds(path):
    """{seed: (ms, tf1, status)} of one phase1_ipopt.py CSV."""
    with open(path) as f:
        return {
            int(r["seed"]): (1e3 * float(r["solve_wall_s"]), float(r["tf1"]), r["status"])
            for r in csv.DictReader(f)
        }


def compare(name, ours, ipopt, csv_path):
    seeds = sorted(set(ours) & set(ipopt))
    if not seeds:
        print(f"{name} vs {csv_path}: no seed in common")
        return
    mine = statistics.median(ours[s][0] for s in seeds)
    theirs = statistics.median(ipopt[s][0] for s in seeds)
    earlier = sum(ours[s][1] < ipopt[s][1] - 1e-6 for s in seeds)
    later = sum(ours[s][1] > ipopt[s][1] + 1e-6 for s in seeds)
    statuses = sorted({ipopt[s][2] for s in seeds})
    print(
        f"{name} vs {csv_path}: median {mine:.1f} ms against {theirs:.1f} ms "
        f"({mine / theirs:.2f} times); mean tf1 "
        f"{statistics.mean(ours[s][1] for s in seeds):.3f} s against "
        f"{statistics.mean(ipopt[s][1] for s in seeds):.3f} s; ours earlier on {earlier}, "
        f"later on {later} of {len(seeds)} seeds; IPOPT: "
        + ", ".join(f"{st} {sum(ipopt[s][2] == st for s in seeds)}" for st in statuses)
    )


def main():
    if len(sys.argv) < 3:
        sys.exit("usage: compare_phase1.py OURS_TRACE IPOPT_CSV...")
    variants = our_variants(sys.argv[1])
    if not variants:
        sys.exit(f"{sys.argv[1]}: no `refine_settings --trace` output")
    for csv_path in sys.argv[2:]:
        ipopt = ipopt_seeds(csv_path)
        for name, ours in variants:
            compare(name, ours, ipopt, csv_path)


if __name__ == "__main__":
    main()
