#!/usr/bin/python3
"""Bitwise fingerprints of granlift's results, and the check that a change keeps them.

Each case is run on 1 and 2 threads; its fingerprint is the SHA-256 of each output it writes
(final_state.csv, forces.csv, series.csv, stress_angular.csv, the datasets of fields.h5, and
summary.json without its timing keys: wall
seconds, rates, thread and rank counts). The fingerprints must agree across thread counts and
with the ones recorded in tests/regression/fingerprints.json.

    fingerprints.py --binary build/granlift            # check (the CTest `regression_fingerprints`)
    fingerprints.py --binary build/granlift --quick    # also the quick study (a few minutes)
    fingerprints.py --binary build/granlift --update   # record new fingerprints
    fingerprints.py --binary build/granlift --ranks 2,3  # also every case under mpirun

With --ranks, `mpirun -np N granlift bench` and `mpirun -np N granlift run` of the tiny studies
(a binary built with MPI) must give the one-process fingerprints: a box cut over N ranks steps
every grain as the whole box does, and measures and writes what the whole box gives.

A change that alters results must say so and why in its commit, and record the new
fingerprints with --update. Exit status: 0 match, 1 mismatch, 2 a case could not run.
"""

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile

import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
RECORD = os.path.join(HERE, "fingerprints.json")
THREADS = (1, 2)
TINY = os.path.join(REPO, "tests", "data", "tiny_lid_study.toml")
QUICK = os.path.join(REPO, "configs", "quick.toml")

# name -> (arguments after the binary, {placeholder}: the output folder)
CASES = {
    "bench-2000-steps": ["bench", "--steps", "2000", "--final-state", "{out}/final_state.csv"],
    "tiny-lid": ["run", TINY, "--out", "{out}"],
    "tiny-lid_no_gravity": ["run", TINY, "--out", "{out}", "--set", "study.mode=lid_no_gravity"],
    "tiny-free_surface": ["run", TINY, "--out", "{out}", "--set", "study.mode=free_surface"],
    "tiny-lid-rolling": ["run", TINY, "--out", "{out}", "--set", "material.rolling_friction=0.1"],
    "tiny-lid-linear": ["run", TINY, "--out", "{out}", "--set", "material.contact_law=\"linear\"",
                        "--set", "material.contact_time=3e-4"],
    # The experiment's size distribution (narrower, to fit the tiny box's 4 d): per-pair
    # coefficients, with a rolling resistance; 11 d long, so that its larger cells still give
    # the nine columns three ranks need.
    "tiny-lid-sizes-rolling": ["run", TINY, "--out", "{out}",
                               "--set", "study.size_distribution=\"truncated_normal\"",
                               "--set", "study.size_std=0.02", "--set",
                               "material.rolling_friction=0.1", "--set", "study.box_d=[11,4,20]"],
}
QUICK_CASES = {"quick": ["run", QUICK, "--out", "{out}", "--set", "output.plots=false"]}
RANK_CASES = tuple(CASES)  # the cases that run on several ranks
FILES = ["final_state.csv", "forces.csv", "series.csv", "stress_angular.csv"]


def sha256(data):
    return hashlib.sha256(data).hexdigest()


def fields_digest(path):
    """SHA-256 over every dataset of an HDF5 file (name, dtype, shape, bytes), in name order."""
    digest = hashlib.sha256()
    with h5py.File(path, "r") as f:
        names = []
        f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset)
                     else None)
        for name in sorted(names):
            data = f[name][()]
            digest.update(name.encode())
            digest.update(str(getattr(data, "dtype", type(data))).encode())
            digest.update(str(getattr(data, "shape", ())).encode())
            digest.update(data.tobytes() if hasattr(data, "tobytes") else repr(data).encode())
    return digest.hexdigest()


def is_timing(key):
    """summary.json keys that depend on the machine and the thread count, not on the result."""
    return key.endswith("wall_s") or key.endswith("_per_s") or key in ("threads", "ranks")


def summary_digest(path):
    with open(path, encoding="utf-8") as fh:
        summary = json.load(fh)
    kept = {k: v for k, v in summary.items() if not is_timing(k)}
    return sha256(json.dumps(kept, sort_keys=True).encode())


def fingerprint(folder):
    prints = {}
    for name in FILES:
        path = os.path.join(folder, name)
        if os.path.isfile(path):
            with open(path, "rb") as fh:
                prints[name] = sha256(fh.read())
    if os.path.isfile(os.path.join(folder, "fields.h5")):
        prints["fields.h5"] = fields_digest(os.path.join(folder, "fields.h5"))
    if os.path.isfile(os.path.join(folder, "summary.json")):
        prints["summary.json"] = summary_digest(os.path.join(folder, "summary.json"))
    return prints


def run_case(binary, args, threads, tmp):
    out = tempfile.mkdtemp(prefix="case_", dir=tmp)
    cmd = [binary] + [a.format(out=out) for a in args] + ["--threads", str(threads)]
    done = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    if done.returncode != 0:
        raise RuntimeError("%s failed (%d):\n%s" % (" ".join(cmd), done.returncode,
                                                     done.stdout[-3000:]))
    prints = fingerprint(out)
    if not prints:
        raise RuntimeError("%s wrote none of the fingerprinted files" % " ".join(cmd))
    return prints


def run_on_ranks(binary, args, ranks, tmp):
    """The case under mpirun on `ranks` ranks of one thread (oversubscribed, root allowed)."""
    out = tempfile.mkdtemp(prefix="ranks_", dir=tmp)
    cmd = (["mpirun", "-np", str(ranks), "--oversubscribe", "--allow-run-as-root", "-x",
            "OMP_NUM_THREADS=1", binary] + [a.format(out=out) for a in args])
    env = dict(os.environ, OMPI_MCA_btl_vader_single_copy_mechanism="none")
    done = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, env=env)
    if done.returncode != 0:
        raise RuntimeError("%s failed (%d):\n%s" % (" ".join(cmd), done.returncode,
                                                     done.stdout[-3000:]))
    said = done.stdout.splitlines()
    if not any(line.split()[:2] == ["ranks", str(ranks)] or "%d ranks x" % ranks in line
               for line in said):
        raise RuntimeError("%s did not run on %d ranks (a binary without MPI?):\n%s"
                           % (" ".join(cmd), ranks, done.stdout[-2000:]))
    return fingerprint(out)


def measure(binary, cases):
    """{case: prints}; raises when thread counts disagree."""
    result, problems = {}, []
    with tempfile.TemporaryDirectory(prefix="granlift_fingerprints_") as tmp:
        for name, args in cases.items():
            by_threads = {t: run_case(binary, args, t, tmp) for t in THREADS}
            first = by_threads[THREADS[0]]
            for t, prints in by_threads.items():
                for key in sorted(set(first) | set(prints)):
                    if first.get(key) != prints.get(key):
                        problems.append("%s: %s differs between %d and %d threads"
                                        % (name, key, THREADS[0], t))
            result[name] = first
    return result, problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--binary", default=os.environ.get("GRANLIFT_BINARY", ""))
    parser.add_argument("--quick", action="store_true", help="also the quick study")
    parser.add_argument("--update", action="store_true", help="record the fingerprints")
    parser.add_argument("--ranks", default="",
                        help="rank counts (e.g. 2,3) on which every case must match one process")
    args = parser.parse_args()
    if not args.binary or not os.access(args.binary, os.X_OK):
        print("fingerprints: no granlift binary (--binary or GRANLIFT_BINARY)", file=sys.stderr)
        return 2
    cases = dict(CASES, **(QUICK_CASES if args.quick else {}))
    try:
        measured, problems = measure(args.binary, cases)
        rank_counts = [int(r) for r in args.ranks.split(",") if r]
        with tempfile.TemporaryDirectory(prefix="granlift_fingerprints_") as tmp:
            for name in RANK_CASES:
                for ranks in rank_counts:
                    if run_on_ranks(args.binary, CASES[name], ranks, tmp) != measured[name]:
                        problems.append("%s: on %d ranks not the result of one" % (name, ranks))
    except RuntimeError as err:
        print("fingerprints: %s" % err, file=sys.stderr)
        return 2
    recorded = {}
    if os.path.isfile(RECORD):
        with open(RECORD, encoding="utf-8") as fh:
            recorded = json.load(fh)
    if args.update:
        recorded.update(measured)
        tmp = RECORD + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(recorded, fh, indent=1, sort_keys=True)
            fh.write("\n")
        os.replace(tmp, RECORD)
        print("fingerprints: recorded %s in %s" % (", ".join(measured), RECORD))
    else:
        for name, prints in measured.items():
            if name not in recorded:
                problems.append("%s: no recorded fingerprint (run with --update)" % name)
                continue
            for key in sorted(set(prints) | set(recorded[name])):
                if prints.get(key) != recorded[name].get(key):
                    problems.append("%s: %s is not the recorded result" % (name, key))
    for line in problems:
        print("fingerprints: " + line, file=sys.stderr)
    if not problems:
        print("fingerprints: %d cases on %s threads match%s"
              % (len(measured), " and ".join(map(str, THREADS)),
                 "; on %s ranks too" % args.ranks if args.ranks else ""))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
