"""The one-node SLURM test cluster (slurm_cluster.py) runs what a job-array workflow needs.

One cluster for the class (started in about a second): a 3-task job array writes one file per
task; a job that depends on an array (afterany) starts only after all its tasks ended; a running
job can be cancelled; a --requeue job requeued while it runs starts again; a TERM sent to the
batch shell alone reaches its trap; and --signal=B:TERM@50 reaches the trap before a 1-minute
time limit (SLURM checks warning signals every 30 s, so this job is submitted first and checked
last, while the others run).

Skipped where the cluster cannot start (not root, slurm-wlm or munge missing), except under
CI=true, where that is a failure. Run: /usr/bin/python3 -m unittest discover -s tests/slurm
"""
import os
import shutil
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from slurm_cluster import SlurmCluster, _list_procs, available  # noqa: E402

ARRAY_SCRIPT = """#!/bin/bash
echo "$SLURM_ARRAY_TASK_ID $SLURM_ARRAY_JOB_ID" > "task_${SLURM_ARRAY_TASK_ID}.txt"
"""

# Bash runs a trap only between commands: `sleep N & wait` lets it run at once.
TIMED_SIGNAL_SCRIPT = """#!/bin/bash
start=$(date +%s)
trap 'echo "TERM after $(( $(date +%s) - start )) s" >> signal.txt; exit 0' TERM
echo ready > ready.txt
sleep 120 &
wait $!
echo "no signal" >> signal.txt
"""


def write(folder, name, text):
    path = os.path.join(folder, name)
    with open(path, 'w') as f:
        f.write(text)
    return path


def read(path):
    with open(path) as f:
        return f.read()


def wait_for_file(path, timeout=20.0, lines=1):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(path) and len(read(path).splitlines()) >= lines:
            return read(path)
        time.sleep(0.1)
    raise AssertionError('%s: fewer than %d lines after %s s' % (path, lines, timeout))


class SlurmClusterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        reason = available()
        if reason:
            if os.environ.get('CI') == 'true':
                raise AssertionError('CI=true needs the SLURM test cluster: ' + reason)
            raise unittest.SkipTest(reason)
        cls.tmp = tempfile.mkdtemp(prefix='granlift-slurm-')
        # 4 CPUs even on a 2-core machine (the jobs sleep): the timed-signal job holds one.
        cls.cluster = SlurmCluster(cls.tmp, cpus=max(4, os.cpu_count() or 1))
        try:
            cls.cluster.start()
            cls.signal_dir = cls.job_dir('timed_signal')
            write(cls.signal_dir, 'job.sh', TIMED_SIGNAL_SCRIPT)
            cls.signal_job = cls.cluster.sbatch(
                ['--time=1', '--signal=B:TERM@50', '-o', 'out.txt', 'job.sh'],
                cwd=cls.signal_dir)
            cls.signal_submitted = time.monotonic()
        except BaseException:
            cls.cluster.stop()
            shutil.rmtree(cls.tmp, ignore_errors=True)
            raise

    @classmethod
    def tearDownClass(cls):
        cluster = cls.cluster
        cluster.stop()
        try:
            left = [(pid, p[3]) for pid, p in _list_procs().items()
                    if p[0] != 'Z' and ('SLURM_CONF=%s' % cluster.conf_path).encode() in p[4]]
            if left:
                raise AssertionError('processes left after stop(): %s' % left)
        finally:
            shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def job_dir(cls, name):
        path = os.path.join(cls.tmp, name)
        os.makedirs(path)
        return path

    def test_1_array_tasks_each_write_their_file(self):
        d = self.job_dir('array')
        write(d, 'array.sh', ARRAY_SCRIPT)
        job = self.cluster.sbatch(['--array=0-2', '-o', 'slurm-%A_%a.out', 'array.sh'], cwd=d)
        states = self.cluster.wait_for(job, timeout=30)
        self.assertEqual(states, {'%s_%d' % (job, i): 'COMPLETED' for i in range(3)})
        for i in range(3):
            self.assertEqual(read(os.path.join(d, 'task_%d.txt' % i)).split(), [str(i), job])

    def test_2_dependent_job_runs_after_the_array(self):
        d = self.job_dir('dependency')
        array = self.cluster.sbatch(
            ['--array=0-1', '-o', '/dev/null', '--wrap',
             'sleep 2; date +%s.%N > end_$SLURM_ARRAY_TASK_ID.txt'], cwd=d)
        dep = self.cluster.sbatch(
            ['--dependency=afterany:%s' % array, '-o', '/dev/null', '--wrap',
             'date +%s.%N > dependent_start.txt; ls end_*.txt > seen.txt'], cwd=d)
        pending = self.cluster.job_records(dep)[0]
        self.assertEqual((pending['JobState'], pending['Reason']), ('PENDING', 'Dependency'))
        self.assertEqual(set(self.cluster.wait_for(array, timeout=30).values()), {'COMPLETED'})
        self.assertEqual(self.cluster.wait_for(dep, timeout=30), {dep: 'COMPLETED'})
        ends = [float(read(os.path.join(d, 'end_%d.txt' % i))) for i in range(2)]
        self.assertGreaterEqual(float(read(os.path.join(d, 'dependent_start.txt'))), max(ends))
        self.assertEqual(read(os.path.join(d, 'seen.txt')).split(), ['end_0.txt', 'end_1.txt'])

    def test_3_running_job_is_cancelled(self):
        d = self.job_dir('cancel')
        job = self.cluster.sbatch(['-o', '/dev/null', '--wrap',
                                   'echo started > started.txt; sleep 60'], cwd=d)
        self.cluster.wait_for_state(job, 'RUNNING')
        wait_for_file(os.path.join(d, 'started.txt'))
        self.assertIn(job, self.cluster.squeue_ids())
        t0 = time.monotonic()
        self.cluster.scancel(job)
        self.assertEqual(self.cluster.wait_for(job, timeout=20), {job: 'CANCELLED'})
        self.assertLess(time.monotonic() - t0, 15)

    def test_4_requeued_job_runs_again(self):
        d = self.job_dir('requeue')
        write(d, 'job.sh', '#!/bin/bash\n'
                           'echo "run ${SLURM_RESTART_COUNT:-0}" >> runs.txt\n'
                           'if [ "${SLURM_RESTART_COUNT:-0}" = 0 ]; then sleep 60; fi\n')
        job = self.cluster.sbatch(['--requeue', '-o', 'out.txt', 'job.sh'], cwd=d)
        wait_for_file(os.path.join(d, 'runs.txt'))
        self.cluster.scontrol(['requeue', job])
        # Requeued jobs wait cred_expire + 1 s (6 s here) before they may start again.
        records = self.cluster.wait_for_records(job, timeout=40)
        self.assertEqual(records[job]['JobState'], 'COMPLETED')
        self.assertEqual(records[job]['Restarts'], '1')
        self.assertEqual(read(os.path.join(d, 'runs.txt')).splitlines(), ['run 0', 'run 1'])

    def test_5_signal_reaches_the_batch_shell_trap(self):
        d = self.job_dir('batch_signal')
        write(d, 'job.sh', TIMED_SIGNAL_SCRIPT)
        job = self.cluster.sbatch(['-o', 'out.txt', 'job.sh'], cwd=d)
        wait_for_file(os.path.join(d, 'ready.txt'))
        self.cluster.scancel(job, '--signal=TERM', '--batch')
        self.assertEqual(self.cluster.wait_for(job, timeout=20), {job: 'COMPLETED'})
        self.assertTrue(read(os.path.join(d, 'signal.txt')).startswith('TERM after'))

    def test_9_signal_before_time_limit(self):
        # Sent at slurmctld's first time-limit check after the start: 0-30 s later.
        left = 50 - (time.monotonic() - self.signal_submitted)
        states = self.cluster.wait_for(self.signal_job, timeout=max(left, 5))
        self.assertEqual(states, {self.signal_job: 'COMPLETED'})
        said = read(os.path.join(self.signal_dir, 'signal.txt')).split()
        self.assertEqual(said[:2], ['TERM', 'after'])
        self.assertLess(int(said[2]), 40)


if __name__ == '__main__':
    unittest.main()
