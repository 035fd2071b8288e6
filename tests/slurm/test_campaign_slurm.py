"""A campaign's SLURM scripts (granlift campaign --emit slurm) on a real one-node SLURM.

Three tiny cases (configs/campaigns/smoke_base.toml, a 1 D drive, a checkpoint every 2,000
steps) are run twice: by the local pool, and as a job array submitted with the emitted
slurm/submit.sh. While the array runs, one task is requeued with `scontrol requeue` (SLURM stops
it; it starts again and resumes its case from the checkpoint) and another gets the time-limit
warning (`scancel --signal=USR1 --batch`: the case checkpoints, the task requeues itself and
resumes). The dependent collect job rebuilds the index and draws the report. Checked: every case
is done in the index, the two disturbed cases resumed, and every case's outputs are bitwise those
of the local campaign. A second test runs one case on 2 ranks (`--emit slurm --ntasks 2`: srun
with PMIx), requeued and resumed: bitwise the local case run on one process.

Needs root, slurm-wlm and munge (skipped otherwise, except under CI=true) and GRANLIFT_BINARY.
Run: GRANLIFT_BINARY=build/granlift /usr/bin/python3 -m unittest discover -s tests/slurm
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

from slurm_cluster import SlurmCluster, available  # noqa: E402

CASES = ('a', 'b', 'c')
OUTPUTS = ('final_state.csv', 'forces.csv', 'series.csv', 'stress_angular.csv', 'packing.csv',
           'summary.json')
TIMING = ('wall_s', 'drive_wall_s', 'particle_steps_per_s', 'drive_particle_steps_per_s')


def campaign_text():
    text = '[campaign]\nname = "slurm-smoke"\nbase = "%s"\n' % os.path.join(
        REPO, 'configs', 'campaigns', 'smoke_base.toml')
    for name, seed in zip(CASES, (3, 4, 5)):
        text += ('[[case]]\nname = "%s"\nstudy.seed = %d\nstudy.displacement_D = 1.0\n'
                 'checkpoint.every = 2000\noutput.plots = false\n' % (name, seed))
    return text


def read(path, mode='r'):
    with open(path, mode) as f:
        return f.read()


def without_timing(summary):
    return {k: v for k, v in summary.items() if k not in TIMING and k not in ('threads', 'ranks')}


class CampaignOnSlurm(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        why = available()
        cls.binary = os.environ.get('GRANLIFT_BINARY', '')
        if not cls.binary:
            why = why or 'GRANLIFT_BINARY is not set'
        if why:
            if os.environ.get('CI') == 'true':
                raise RuntimeError('the SLURM campaign test cannot run under CI: ' + why)
            raise unittest.SkipTest(why)
        cls.binary = os.path.abspath(cls.binary)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix='granlift_slurm_campaign_')
        self.file = os.path.join(self.tmp, 'campaign.toml')
        with open(self.file, 'w') as f:
            f.write(campaign_text())

    def tearDown(self):
        if not any(e for _, e in getattr(self._outcome, 'errors', []) if e):
            shutil.rmtree(self.tmp, ignore_errors=True)
        else:
            print('campaign folders kept in', self.tmp)

    def granlift(self, *args, env=None):
        return subprocess.run([self.binary, *args], capture_output=True, text=True, env=env,
                              timeout=300)

    def wait_for_checkpoint(self, folder, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if os.path.exists(os.path.join(folder, 'checkpoint.h5')):
                return
            time.sleep(0.02)
        self.fail('no checkpoint in %s after %s s' % (folder, timeout))

    def test_array_with_a_requeued_and_a_warned_task_gives_the_local_campaign(self):
        local = os.path.join(self.tmp, 'local')
        r = self.granlift('campaign', self.file, '--out', local, '--jobs', '1', '--threads', '1')
        self.assertEqual(r.returncode, 0, r.stderr)

        cluster_dir = os.path.join(self.tmp, 'cluster')
        r = self.granlift('campaign', self.file, '--out', cluster_dir, '--emit', 'slurm',
                          '--cpus-per-task', '1', '--time', '00:10:00', '--throttle', '3')
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ('array.sbatch', 'collect.sbatch', 'submit.sh'):
            self.assertTrue(os.access(os.path.join(cluster_dir, 'slurm', name), os.X_OK), name)
        index = json.loads(read(os.path.join(cluster_dir, 'campaign.json')))
        folders = {c['name']: os.path.join(cluster_dir, c['folder']) for c in index['cases']}

        with SlurmCluster(self.tmp, cpus=4) as cluster:
            env = dict(cluster.env, GRANLIFT=self.binary)  # sbatch exports it to the jobs
            r = subprocess.run([os.path.join(cluster_dir, 'slurm', 'submit.sh')], cwd=self.tmp,
                               env=env, capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            words = r.stdout.split()
            array, collect = words[2].rstrip(','), words[5]

            # Task 1: requeued while it runs; task 2: the time-limit warning.
            self.wait_for_checkpoint(folders['b'])
            cluster.scontrol(['requeue', '%s_1' % array])
            self.wait_for_checkpoint(folders['c'])
            cluster.scancel('%s_2' % array, '--signal=USR1', '--batch')

            try:
                cluster.wait_for(collect, timeout=240)
            except Exception:
                print(cluster.logs())
                for log in sorted(os.listdir(os.path.join(cluster_dir, 'slurm', 'logs'))):
                    print(log, read(os.path.join(cluster_dir, 'slurm', 'logs', log)))
                raise

        index = json.loads(read(os.path.join(cluster_dir, 'campaign.json')))
        self.assertEqual([c['status'] for c in index['cases']], ['done'] * 3, index)
        self.assertEqual([c['exit_status'] for c in index['cases']], [0] * 3)
        for name in ('b', 'c'):
            self.assertIn('resumed from', read(os.path.join(folders[name], 'log.txt')), name)
        logs = ''.join(read(os.path.join(cluster_dir, 'slurm', 'logs', f))
                       for f in os.listdir(os.path.join(cluster_dir, 'slurm', 'logs')))
        self.assertIn('requeued to continue from the checkpoint', logs)
        for name in CASES:
            for out in OUTPUTS:
                a = os.path.join(local, 'cases', name, out)
                b = os.path.join(folders[name], out)
                if out == 'summary.json':
                    self.assertEqual(without_timing(json.loads(read(a))),
                                     without_timing(json.loads(read(b))), name)
                else:
                    self.assertEqual(read(a, 'rb'), read(b, 'rb'), '%s/%s differs' % (name, out))
        if os.path.exists(os.path.join(REPO, 'analysis', 'report.py')):
            self.assertTrue(os.path.exists(os.path.join(cluster_dir, 'report', 'index.html')))

    def test_a_case_on_two_ranks_gives_the_local_campaign(self):
        # One case (--ntasks 2: srun starts its two ranks; PMIx, Debian's OpenMPI and SLURM)
        # stopped by `scontrol requeue` and resumed, bitwise the one-process case.
        with open(self.file, 'w') as f:
            f.write(campaign_text().split('[[case]]\n')[0] + '[[case]]\n' +
                    campaign_text().split('[[case]]\n')[1])
        local = os.path.join(self.tmp, 'local')
        r = self.granlift('campaign', self.file, '--out', local, '--jobs', '1', '--threads', '1')
        self.assertEqual(r.returncode, 0, r.stderr)
        cluster_dir = os.path.join(self.tmp, 'ranks')
        r = self.granlift('campaign', self.file, '--out', cluster_dir, '--emit', 'slurm',
                          '--ntasks', '2', '--time', '00:10:00')
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn('#SBATCH --ntasks=2', read(os.path.join(cluster_dir, 'slurm', 'array.sbatch')))
        index = json.loads(read(os.path.join(cluster_dir, 'campaign.json')))
        folder = os.path.join(cluster_dir, index['cases'][0]['folder'])
        with SlurmCluster(self.tmp, cpus=4) as cluster:
            env = dict(cluster.env, GRANLIFT=self.binary, SLURM_MPI_TYPE='pmix',
                       OMP_WAIT_POLICY='passive',
                       OMPI_MCA_btl_vader_single_copy_mechanism='none')
            r = subprocess.run([os.path.join(cluster_dir, 'slurm', 'submit.sh')], cwd=self.tmp,
                               env=env, capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            words = r.stdout.split()
            array, collect = words[2].rstrip(','), words[5]
            self.wait_for_checkpoint(folder)
            cluster.scontrol(['requeue', '%s_0' % array])
            try:
                cluster.wait_for(collect, timeout=240)
            except Exception:
                print(cluster.logs())
                raise
        log = read(os.path.join(folder, 'log.txt'))
        self.assertIn('2 ranks x 1 threads', log)
        self.assertIn('resumed from', log)
        self.assertEqual(json.loads(read(os.path.join(folder, 'summary.json')))['ranks'], 2)
        for out in OUTPUTS:
            a = os.path.join(local, 'cases', 'a', out)
            b = os.path.join(folder, out)
            if out == 'summary.json':
                self.assertEqual(without_timing(json.loads(read(a))),
                                 without_timing(json.loads(read(b))))
            else:
                self.assertEqual(read(a, 'rb'), read(b, 'rb'), '%s differs' % out)


if __name__ == '__main__':
    unittest.main()
