"""`mpirun -np N granlift run`: the study and the generic run on several ranks give the
one-process run's files bit for bit, and a run stopped on N ranks resumes on M ranks or on one
process to the same bits: the study on 2 ranks x 1 thread and 3 x 2, stopped on 2 and resumed
on 3 and on one process; the generic run on 2 x 1 and 4 x 1, stopped on 2 and resumed on 3.

Needs a granlift built with MPI (GRANLIFT_BINARY) and mpirun (Debian's openmpi-bin); ranks are
oversubscribed on a 2-core machine and root is allowed, as in CI. The tiny lid study (about 550
grains, a few seconds) and a 400-grain generic run.
"""

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import h5py
import numpy

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
TINY = os.path.join(REPO, "tests", "data", "tiny_lid_study.toml")
BINARY = os.environ.get("GRANLIFT_BINARY", os.path.join(REPO, "build", "granlift"))
STUDY_FILES = ["final_state.csv", "forces.csv", "series.csv", "stress_angular.csv",
               "packing.csv", "packing.json"]
# Passive OpenMP waits: more threads than cores spin against each other otherwise. (The test
# runs alone: ranks polling for messages crawl when another process shares the cores.)
ENV = dict(os.environ, OMPI_MCA_btl_vader_single_copy_mechanism="none", OMP_NUM_THREADS="1",
           OMP_WAIT_POLICY="passive")


def command(ranks, threads, args):
    """granlift `args` on `ranks` MPI ranks (0: without mpirun) of `threads` threads each."""
    run = [BINARY] + args + ["--threads", str(threads)]
    if ranks == 0:
        return run
    return ["mpirun", "-np", str(ranks), "--oversubscribe", "--allow-run-as-root"] + run


def read(path):
    with open(path, "rb") as fh:
        return fh.read()


def summary_without_timing(folder):
    with open(os.path.join(folder, "summary.json"), encoding="utf-8") as fh:
        s = json.load(fh)
    return {k: v for k, v in s.items()
            if not (k.endswith("wall_s") or k.endswith("_per_s") or k in ("threads", "ranks"))}


def fields(folder):
    with h5py.File(os.path.join(folder, "fields.h5"), "r") as f:
        return {name: f[name][()] for name in f}


class RunsOnRanks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="granlift_ranks_")
        cls.straight = os.path.join(cls.tmp, "straight")
        cls.run_ok(0, 1, ["run", TINY, "--out", cls.straight])

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def run_ok(cls, ranks, threads, args):
        done = subprocess.run(command(ranks, threads, args), cwd=REPO, env=ENV,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              universal_newlines=True, timeout=600)
        if done.returncode != 0:
            raise AssertionError("%s exited with %d:\n%s" % (" ".join(command(ranks, threads, args)),
                                                            done.returncode, done.stdout[-3000:]))
        return done.stdout

    def assert_same_study(self, folder):
        for name in STUDY_FILES:
            self.assertEqual(read(os.path.join(self.straight, name)),
                             read(os.path.join(folder, name)), "%s differs" % name)
        self.assertEqual(summary_without_timing(self.straight), summary_without_timing(folder))
        ours, theirs = fields(self.straight), fields(folder)
        self.assertEqual(sorted(ours), sorted(theirs))
        for name in ours:
            self.assertTrue(numpy.array_equal(ours[name], theirs[name]), "fields %s" % name)

    def test_the_study_on_two_and_three_ranks_is_the_one_process_study(self):
        for ranks, threads in ((2, 1), (3, 2)):
            out = os.path.join(self.tmp, "ranks%d" % ranks)
            stdout = self.run_ok(ranks, threads, ["run", TINY, "--out", out])
            self.assertIn("%d ranks x %d threads" % (ranks, threads), read(
                os.path.join(out, "log.txt")).decode())
            self.assertEqual(stdout.count("granlift study: mode lid"), 1, "rank 0 logs alone")
            self.assert_same_study(out)
            with open(os.path.join(out, "summary.json"), encoding="utf-8") as fh:
                self.assertEqual(json.load(fh)["ranks"], ranks)

    def interrupt(self, ranks, args, ready, signal_ranks):
        """Starts granlift `args` on `ranks` ranks and, once `ready()` holds, sends SIGTERM to
        the ranks themselves (as SLURM does to a job's tasks) or to mpirun (which passes it on);
        requires a checkpointed stop: exit status 143, or 1 from a signalled mpirun."""
        with open(os.path.join(self.tmp, "interrupted.log"), "a", encoding="utf-8") as log:
            proc = subprocess.Popen(command(ranks, 1, args), cwd=REPO, env=ENV, stdout=log,
                                    stderr=subprocess.STDOUT)
            started = time.monotonic()
            while proc.poll() is None and not ready() and time.monotonic() - started < 300:
                time.sleep(0.01)
            self.assertIsNone(proc.poll(), "the run ended before it was interrupted")
            if signal_ranks:
                children = subprocess.run(["pgrep", "-P", str(proc.pid)], stdout=subprocess.PIPE,
                                          universal_newlines=True).stdout.split()
                self.assertEqual(len(children), ranks)
                for pid in children:
                    os.kill(int(pid), signal.SIGTERM)
            else:
                proc.send_signal(signal.SIGTERM)
            self.assertEqual(proc.wait(timeout=120), 128 + signal.SIGTERM if signal_ranks else 1)

    def test_a_study_stopped_on_two_ranks_resumes_on_three_and_on_one(self):
        broken = os.path.join(self.tmp, "broken")
        args = ["run", TINY, "--out", broken, "--set", "checkpoint.every=700"]
        log_txt = os.path.join(broken, "log.txt")
        self.interrupt(2, args, lambda: os.path.isfile(log_txt) and
                       "\ndrive:" in read(log_txt).decode(), signal_ranks=True)
        text = read(log_txt).decode()
        self.assertEqual(text.count("stopped by SIGTERM"), 1, text[-2000:])
        self.assertTrue(os.path.isfile(os.path.join(broken, "checkpoint.h5")))
        for ranks, threads in ((3, 1), (0, 2)):
            folder = os.path.join(self.tmp, "resumed%d" % ranks)
            shutil.copytree(broken, folder)
            self.run_ok(ranks, threads, ["run", TINY, "--out", folder, "--set",
                                         "checkpoint.every=700", "--resume"])
            self.assert_same_study(folder)

    def test_the_generic_run_on_2_and_4_ranks_is_the_one_process_run_and_resumes_on_another_count(self):
        folder = os.path.join(self.tmp, "generic")
        os.makedirs(folder)
        with open(os.path.join(folder, "state.csv"), "w", encoding="utf-8") as fh:
            fh.write("id,x,y,z,vx,vy,vz,wx,wy,wz,diameter,density\n")
            gid = 0
            for k in range(4):
                for j in range(5):
                    for i in range(20):
                        fh.write("%d,%r,%r,%r,%r,0,0,0,%r,0,1.5e-3,2500\n" % (
                            gid, (i + 0.5) * 1.8e-3, (j + 0.5) * 1.8e-3, 9.5e-3 + k * 1.8e-3,
                            0.01 * ((gid * 7) % 5 - 2), 0.5 * ((gid * 3) % 7 - 3)))
                        gid += 1
        config = os.path.join(folder, "run.toml")
        with open(config, "w", encoding="utf-8") as fh:
            fh.write("[domain]\nx = [0.0, 0.036]\ny = [0.0, 0.009]\nz = [0.0, 0.02]\n"
                     "[time]\ndt = 1e-5\nsteps = 150000\n[particles]\nfile = \"%s\"\n"
                     "[bottom_wall]\nz = 0.0\nvelocity = [0.02, 0.0, 0.0]\n"
                     "[cylinder]\ncenter = [0.018, 0.005]\ndiameter = 0.004\n"
                     "[output]\nseries_every = 100\n[checkpoint]\nevery = 5000\n"
                     % os.path.join(folder, "state.csv"))
        one, two, four, broken = (os.path.join(folder, name)
                                  for name in ("one", "two", "four", "broken"))
        self.run_ok(0, 1, ["run", config, "--out", one])
        self.run_ok(2, 1, ["run", config, "--out", two])
        self.run_ok(4, 1, ["run", config, "--out", four])
        # Stopped on 2 ranks after its first checkpoint, resumed on 3.
        self.interrupt(2, ["run", config, "--out", broken],
                       lambda: os.path.isfile(os.path.join(broken, "checkpoint.h5")),
                       signal_ranks=False)
        self.assertIn("stopped by SIGTERM", read(os.path.join(broken, "log.txt")).decode())
        self.run_ok(3, 1, ["run", config, "--out", broken, "--resume"])
        for name in ("final_state.csv", "series.csv"):
            for other in (two, four, broken):
                self.assertEqual(read(os.path.join(one, name)), read(os.path.join(other, name)),
                                 "%s of %s" % (name, other))

if __name__ == "__main__":
    unittest.main()
