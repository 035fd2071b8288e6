"""A throwaway one-node SLURM cluster for tests (Debian 12: slurm-wlm 22.05 and munge).

    with SlurmCluster(workdir) as cluster:
        job = cluster.sbatch(['--array=0-2', 'job.sh'], cwd=workdir)
        states = cluster.wait_for(job, timeout=60)   # {'12_0': 'COMPLETED', ...}

Everything lives in a fresh folder under workdir: a munge key and a private munged (own socket,
pid and seed file), a slurm.conf that points SLURM at that socket (AuthInfo=socket=...), state,
spool, pid and log files, and two free TCP ports for slurmctld and slurmd. The daemons run in
the foreground (-D) in their own sessions and are stopped by pid on exit, with every job step
(slurmstepd and what it started) found through the cluster's SLURM_CONF in its environment.
Nothing outside the folder is read or written (no /etc/slurm, no /etc/munge, no system daemon).

Accounting is off (no slurmdbd, so no sacct): wait_for() polls `scontrol show job` while the
job is in the queue and returns the last state it saw of each task. Needs root (slurmd runs
jobs as their owner) and Python's standard library only.
"""
import os
import re
import shutil
import signal
import socket
import stat
import subprocess
import tempfile
import time

SBIN = ('/usr/sbin', '/usr/bin', '/sbin', '/bin')
DAEMONS = ('munged', 'slurmctld', 'slurmd', 'slurmstepd')
CLIENTS = ('munge', 'unmunge', 'sbatch', 'squeue', 'scancel', 'scontrol', 'sinfo')
# Inherited variables that change what the SLURM commands do (a test run inside a real job, a
# user's SBATCH_PARTITION, ...): dropped from the cluster's environment.
_FOREIGN_ENV = re.compile(r'^(SLURM_|SBATCH_|SALLOC_|SRUN_|SQUEUE_|SINFO_|SCONTROL_|SCANCEL_)')
_MARKER = 'GRANLIFT_SLURM_CLUSTER'


class SlurmError(RuntimeError):
    """A SLURM command or daemon failed; the message carries its output or the daemons' logs."""


def _which(name):
    path = shutil.which(name)
    if path:
        return path
    for folder in SBIN:
        candidate = os.path.join(folder, name)
        if os.access(candidate, os.X_OK):
            return candidate
    return None


def available():
    """None when a cluster can start here, else why not (tests skip then, or fail under CI)."""
    if not hasattr(os, 'geteuid') or not os.path.isdir('/proc'):
        return 'needs Linux'
    if os.geteuid() != 0:
        return 'needs root (slurmd runs jobs as their owner; SlurmUser=root)'
    missing = [name for name in DAEMONS + CLIENTS if not _which(name)]
    if missing:
        return ('missing %s (Debian: apt-get install slurm-wlm munge)' % ' '.join(missing))
    return None


def _free_ports(count):
    """Ports the kernel hands out for port 0, held open together so that they differ."""
    socks = []
    try:
        for _ in range(count):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(('127.0.0.1', 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def _short_hostname():
    try:
        out = subprocess.run(['hostname', '-s'], capture_output=True, text=True, timeout=10)
        if out.returncode == 0 and out.stdout.strip():
            return out.stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        pass
    return socket.gethostname().split('.')[0]


def _world_traversable(path):
    """munged refuses a socket in a folder that some ancestor keeps from others (e.g. /root)."""
    path = os.path.abspath(path)
    while True:
        if not os.stat(path).st_mode & stat.S_IXOTH:
            return False
        parent = os.path.dirname(path)
        if parent == path:
            return True
        path = parent


def _tail(path, lines):
    try:
        with open(path, 'rb') as f:
            data = f.read().decode('utf-8', 'replace').splitlines()
    except OSError as e:
        return '(%s)' % e
    return '\n'.join(data[-lines:])


_FIELD = re.compile(r'(\S+?)=(.*?)(?=\s+[A-Za-z][A-Za-z0-9_:/]*=|\s*$)')


def parse_job_record(line):
    """One line of `scontrol show job -o` as a dict of its Key=Value fields."""
    return {m.group(1): m.group(2) for m in _FIELD.finditer(line.strip())}


def record_key(record):
    """'ARRAYJOB_TASK' for a task of an array ('12_0'; '12_1-2' for still pending ones), else
    the job id."""
    if 'ArrayJobId' in record and 'ArrayTaskId' in record:
        return '%s_%s' % (record['ArrayJobId'], record['ArrayTaskId'])
    return record.get('JobId', '?')


class SlurmCluster:
    """Context manager: a one-node SLURM cluster (slurmctld, slurmd, munged) under workdir.

    cpus: CPUs of the node (default: nproc; more than the hardware has is allowed, through
      SlurmdParameters=config_overrides, for tests of many small concurrent tasks).
    cred_expire: AuthInfo cred_expire in seconds (SLURM's minimum 5); a requeued job waits
      cred_expire + 1 s before it may start again (SLURM's default, 120 s, is too slow).
    min_job_age: seconds a finished job stays visible to scontrol (MinJobAge).
    """

    def __init__(self, workdir, cpus=None, cred_expire=5, min_job_age=60, start_timeout=60.0,
                 debug='info'):
        self.workdir = os.path.abspath(workdir)
        if not cpus:  # nproc: the CPUs this process may run on
            cpus = (len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity')
                    else os.cpu_count()) or 1
        self.cpus = int(cpus)
        self.cred_expire = max(5, int(cred_expire))
        self.min_job_age = int(min_job_age)
        self.start_timeout = float(start_timeout)
        self.debug = debug
        self.hostname = None
        self.root = None           # the private folder
        self.conf_path = None      # its slurm.conf
        self.munge_socket = None
        self.env = None            # environment for SLURM commands and jobs (SLURM_CONF set)
        self.ctld_port = self.slurmd_port = None
        self._bins = {}
        self._procs = {}           # name -> Popen
        self._munge_dir_extra = None
        self._started = False

    # -- lifecycle -------------------------------------------------------------------------
    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def start(self):
        reason = available()
        if reason:
            raise SlurmError('SLURM test cluster unavailable: ' + reason)
        self._bins = {name: _which(name) for name in DAEMONS + CLIENTS}
        os.makedirs(self.workdir, exist_ok=True)
        self.root = tempfile.mkdtemp(prefix='slurm-', dir=self.workdir)
        self._started = True
        try:
            os.chmod(self.root, 0o755)
            self._start_munge()
            self._write_conf()
            self._start_slurm()
        except BaseException:
            self.stop()
            raise
        return self

    def stop(self):
        """Cancels every job, stops slurmd and slurmctld, kills what is left of the jobs, stops
        munged. Safe to call twice."""
        if not self._started:
            return
        self._started = False
        try:
            if 'slurmctld' in self._procs and self._procs['slurmctld'].poll() is None:
                self._cancel_all(timeout=10)
        except Exception:  # the daemons are stopped below anyway
            pass
        for name in ('slurmd', 'slurmctld'):
            self._terminate(name)
        self._kill_leftovers()
        self._terminate('munged')
        if self._munge_dir_extra:
            shutil.rmtree(self._munge_dir_extra, ignore_errors=True)
            self._munge_dir_extra = None

    # -- SLURM commands ----------------------------------------------------------------------
    def run(self, args, check=True, timeout=30, cwd=None, input=None):
        """Runs a SLURM command (name or path first) with the cluster's environment; returns
        the CompletedProcess (text); raises SlurmError on a non-zero exit when check."""
        args = [str(a) for a in args]
        if args and args[0] in self._bins:
            args[0] = self._bins[args[0]]
        try:
            proc = subprocess.run(args, env=self.env, cwd=cwd, input=input, capture_output=True,
                                  text=True, timeout=timeout)
        except subprocess.TimeoutExpired as e:
            raise SlurmError('%s timed out after %s s' % (' '.join(args), timeout)) from e
        if check and proc.returncode != 0:
            raise SlurmError('%s failed (exit %d): %s%s' % (
                ' '.join(args), proc.returncode, proc.stderr.strip(), proc.stdout.strip()))
        return proc

    def sbatch(self, args, cwd=None, script=None):
        """Submits a batch job; returns its id as a string ('12'; an array's tasks are then
        '12_0', '12_1', ...). args: sbatch options and the script path; or script: the text of
        the script, given on stdin."""
        if isinstance(args, str):
            raise TypeError('sbatch args: a list of strings')
        out = self.run(['sbatch', '--parsable'] + list(args), cwd=cwd, input=script).stdout
        job = out.strip().split(';')[0]
        if not job.isdigit():
            raise SlurmError('sbatch printed no job id: %r' % out)
        return job

    def squeue_ids(self, jobid=None):
        """Ids in the queue (pending, running, completing), one per array task ('12_0')."""
        args = ['squeue', '-h', '-r', '-o', '%i']
        if jobid is not None:
            args += ['-j', str(jobid)]
        proc = self.run(args, check=False)
        if proc.returncode != 0:
            if 'Invalid job id' in proc.stderr:
                return []
            raise SlurmError('squeue failed: ' + proc.stderr.strip())
        return [line.strip() for line in proc.stdout.splitlines() if line.strip()]

    def scancel(self, jobid, *options):
        """scancel [options] jobid (e.g. scancel(job, '--signal=TERM', '--batch'))."""
        self.run(['scancel'] + list(options) + [str(jobid)])

    def scontrol(self, args):
        """scontrol args...; returns its stdout."""
        if isinstance(args, str):
            args = args.split()
        return self.run(['scontrol'] + list(args)).stdout

    def job_records(self, jobid):
        """`scontrol show job -o jobid` as a list of dicts (an array: one per task, and one for
        its still pending tasks); [] once SLURM has forgotten the job (MinJobAge)."""
        proc = self.run(['scontrol', 'show', 'job', '-o', str(jobid)], check=False)
        if proc.returncode != 0:
            if 'Invalid job id' in proc.stderr:
                return []
            raise SlurmError('scontrol show job %s failed: %s' % (jobid, proc.stderr.strip()))
        return [parse_job_record(line) for line in proc.stdout.splitlines() if '=' in line]

    def wait_for(self, jobid, timeout=60.0, poll=0.5):
        """Waits until no task of the job (all of an array) is in the queue any more; returns
        {task key: final JobState}, keys as record_key() ('12_0', ..., or '13'). A requeued job
        counts as in the queue until it has run again. Raises TimeoutError (with the queue and
        the daemons' logs) after timeout seconds."""
        return {k: r.get('JobState', 'UNKNOWN')
                for k, r in self.wait_for_records(jobid, timeout, poll).items()}

    def wait_for_records(self, jobid, timeout=60.0, poll=0.5):
        """As wait_for, but {task key: last `scontrol show job` record (dict)}, with ExitCode,
        Restarts, RunTime, StdOut, ..."""
        deadline = time.monotonic() + timeout
        seen = {}
        while True:
            self._merge(seen, self.job_records(jobid))
            if not self.squeue_ids(jobid):
                self._merge(seen, self.job_records(jobid))  # COMPLETING -> its final state
                if not seen:
                    raise SlurmError('job %s is unknown to slurmctld' % jobid)
                return seen
            self._check_daemons()
            if time.monotonic() > deadline:
                raise TimeoutError('job %s still queued after %s s: %s\n%s' % (
                    jobid, timeout, self.squeue_ids(jobid), self.logs()))
            time.sleep(poll)

    def wait_for_state(self, jobid, state='RUNNING', timeout=30.0, poll=0.25):
        """Waits until a record of jobid ('12', '12_1') is in state; returns that record."""
        deadline = time.monotonic() + timeout
        while True:
            for rec in self.job_records(jobid):
                if rec.get('JobState') == state:
                    return rec
            self._check_daemons()
            if time.monotonic() > deadline:
                raise TimeoutError('job %s not %s after %s s: %s\n%s' % (
                    jobid, state, timeout,
                    [(record_key(r), r.get('JobState'), r.get('Reason'))
                     for r in self.job_records(jobid)], self.logs()))
            time.sleep(poll)

    def logs(self, lines=25):
        """The tails of the daemons' logs, for error messages."""
        parts = []
        for name in ('slurmctld.log', 'slurmd.log', 'slurmctld.stderr', 'slurmd.stderr',
                     'munged.log'):
            path = os.path.join(self.root or '', name)
            if os.path.exists(path):
                parts.append('--- %s ---\n%s' % (path, _tail(path, lines)))
        return '\n'.join(parts)

    # -- internals ---------------------------------------------------------------------------
    @staticmethod
    def _merge(seen, records):
        if not records:
            return  # forgotten (MinJobAge): keep what was seen
        keys = {record_key(r): r for r in records}
        # A pending array's range record ('12_1-2') splits into task records: drop it.
        for key in [k for k in seen if not k.split('_')[-1].isdigit() and k not in keys]:
            del seen[key]
        seen.update(keys)

    def _start_munge(self):
        munge_dir = os.path.join(self.root, 'munge')
        sock = os.path.join(munge_dir, 'munge.socket')
        if not _world_traversable(self.root) or len(sock) > 100:
            # munged wants o+x on every folder above its socket, and AF_UNIX paths are short.
            munge_dir = self._munge_dir_extra = tempfile.mkdtemp(prefix='glmunge-')
            sock = os.path.join(munge_dir, 'munge.socket')
        os.makedirs(munge_dir, exist_ok=True)
        os.chmod(munge_dir, 0o755)
        key = os.path.join(munge_dir, 'munge.key')
        with open(os.open(key, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o400), 'wb') as f:
            f.write(os.urandom(128))  # what mungekey --create writes: 1024 random bits
        os.chmod(key, 0o400)
        self.munge_socket = sock
        self.env = {k: v for k, v in os.environ.items() if not _FOREIGN_ENV.match(k)}
        self.env[_MARKER] = self.root
        log = os.path.join(self.root, 'munged.log')
        # -F: in the foreground munged logs to stderr (--log-file is not used then).
        self._spawn('munged', [self._bins['munged'], '-F', '--key-file=' + key,
                               '--socket=' + sock, '--pid-file=' + os.path.join(munge_dir,
                                                                               'munged.pid'),
                               '--seed-file=' + os.path.join(munge_dir, 'munged.seed'),
                               '--num-threads=2'], log)
        deadline = time.monotonic() + 15
        while True:
            err = self._munge_roundtrip()
            if err is None:
                return
            if self._procs['munged'].poll() is not None or time.monotonic() > deadline:
                raise SlurmError('munged did not start: %s\n--- %s ---\n%s' % (
                    err, log, _tail(log, 30)))
            time.sleep(0.1)

    def _munge_roundtrip(self):
        try:
            cred = subprocess.run([self._bins['munge'], '-n', '-S', self.munge_socket],
                                  capture_output=True, timeout=10, env=self.env)
            if cred.returncode != 0:
                return cred.stderr.decode(errors='replace').strip()
            back = subprocess.run([self._bins['unmunge'], '-S', self.munge_socket],
                                  input=cred.stdout, capture_output=True, timeout=10,
                                  env=self.env)
            if back.returncode != 0:
                return back.stderr.decode(errors='replace').strip()
        except (OSError, subprocess.TimeoutExpired) as e:
            return str(e)
        return None

    def _write_conf(self):
        r = self.root
        for d in ('state', 'spool'):
            os.makedirs(os.path.join(r, d), mode=0o755)
        self.hostname = _short_hostname()
        self.ctld_port, self.slurmd_port = _free_ports(2)
        self.conf_path = os.path.join(r, 'slurm.conf')
        lines = [
            'ClusterName=granlifttest',
            # The host's own short name (slurmctld only runs where it is named), reached at
            # 127.0.0.1 whatever the name resolves to.
            'SlurmctldHost=%s(127.0.0.1)' % self.hostname,
            'SlurmctldPort=%d' % self.ctld_port,
            'SlurmdPort=%d' % self.slurmd_port,
            'AuthType=auth/munge',
            'CredType=cred/munge',
            # The private munged, for auth and job credentials both; cred_expire also sets how
            # long a requeued job waits before it may start again (cred_expire + 1 s).
            'AuthInfo=socket=%s,cred_expire=%d' % (self.munge_socket, self.cred_expire),
            'SlurmUser=root',
            'SlurmdUser=root',
            'StateSaveLocation=%s/state' % r,
            'SlurmdSpoolDir=%s/spool' % r,
            'SlurmctldPidFile=%s/slurmctld.pid' % r,
            'SlurmdPidFile=%s/slurmd.pid' % r,
            'SlurmctldLogFile=%s/slurmctld.log' % r,
            'SlurmdLogFile=%s/slurmd.log' % r,
            'SlurmctldDebug=%s' % self.debug,
            'SlurmdDebug=%s' % self.debug,
            'MailProg=/bin/true',
            'ProctrackType=proctrack/linuxproc',
            'TaskPlugin=task/none',
            'MpiDefault=none',
            'SelectType=select/cons_tres',
            'SelectTypeParameters=CR_CPU',
            'SchedulerType=sched/backfill',
            # Main scheduler and backfill every second (defaults: 60 s and 30 s).
            'SchedulerParameters=sched_interval=1,bf_interval=1,bf_resolution=1',
            # Trust CPUs= even where the hardware has fewer (cpus > nproc).
            'SlurmdParameters=config_overrides',
            'ReturnToService=2',
            'JobRequeue=1',
            'JobAcctGatherType=jobacct_gather/none',
            'AccountingStorageType=accounting_storage/none',
            'JobCompType=jobcomp/none',
            'KillWait=2',
            'MinJobAge=%d' % self.min_job_age,
            'InactiveLimit=0',
            'NodeName=%s NodeAddr=127.0.0.1 CPUs=%d RealMemory=256 State=UNKNOWN'
            % (self.hostname, self.cpus),
            'PartitionName=debug Nodes=%s Default=YES MaxTime=INFINITE State=UP'
            % self.hostname,
        ]
        with open(self.conf_path, 'w') as f:
            f.write('# Throwaway test cluster (tests/slurm/slurm_cluster.py)\n')
            f.write('\n'.join(lines) + '\n')
        self.env['SLURM_CONF'] = self.conf_path

    def _start_slurm(self):
        conf = self.conf_path
        self._spawn('slurmctld', [self._bins['slurmctld'], '-D', '-i', '-f', conf],
                    os.path.join(self.root, 'slurmctld.stderr'))
        self._spawn('slurmd', [self._bins['slurmd'], '-D', '-f', conf, '-N', self.hostname],
                    os.path.join(self.root, 'slurmd.stderr'))
        deadline = time.monotonic() + self.start_timeout
        while True:
            for name in ('slurmctld', 'slurmd'):
                if self._procs[name].poll() is not None:
                    raise SlurmError('%s exited (%s) while starting\n%s' % (
                        name, self._procs[name].returncode, self.logs(40)))
            proc = self.run(['sinfo', '-h', '-N', '-n', self.hostname, '-o', '%T'], check=False,
                            timeout=15)
            state = proc.stdout.strip() or proc.stderr.strip()
            if proc.returncode == 0 and proc.stdout.strip() == 'idle':
                return
            if time.monotonic() > deadline:
                raise SlurmError('node %s not idle after %s s (sinfo: %s)\n%s' % (
                    self.hostname, self.start_timeout, state, self.logs(40)))
            time.sleep(0.25)

    def _spawn(self, name, args, log):
        with open(log, 'ab') as out:
            self._procs[name] = subprocess.Popen(
                args, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                env=self.env, cwd=self.root, start_new_session=True)

    def _check_daemons(self):
        for name, proc in self._procs.items():
            if proc.poll() is not None:
                raise SlurmError('%s exited (%s)\n%s' % (name, proc.returncode, self.logs(40)))

    def _cancel_all(self, timeout):
        jobs = sorted({i.split('_')[0] for i in self.squeue_ids()})
        if not jobs:
            return
        self.run(['scancel'] + jobs, check=False)
        deadline = time.monotonic() + timeout
        while self.squeue_ids() and time.monotonic() < deadline:
            time.sleep(0.25)

    def _terminate(self, name, timeout=10.0):
        proc = self._procs.pop(name, None)
        if proc is None:
            return
        for sig, wait in ((signal.SIGTERM, timeout), (signal.SIGKILL, 5.0)):
            if proc.poll() is not None:
                break
            try:
                os.killpg(proc.pid, sig)  # its session's group: slurmscriptd too
            except ProcessLookupError:
                pass
            try:
                proc.wait(wait)
            except subprocess.TimeoutExpired:
                pass
        # Whatever is left in its group (the leader has exited).
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def _kill_leftovers(self, timeout=5.0):
        """slurmstepd setsid()s away from slurmd, and the jobs' processes live in its session:
        they are found by the cluster's marker in their environment (slurmstepd inherits
        slurmd's, a job gets sbatch's) and killed with everything in their sessions."""
        protect = set()
        pid = os.getpid()
        while pid > 1:  # this process and its ancestors are never touched
            protect.add(pid)
            st = _proc_stat(pid)
            pid = st[1] if st else 1
        own_sid = os.getsid(0)
        needles = [('%s=%s' % (_MARKER, self.root)).encode() + b'\0',
                   ('SLURM_CONF=%s' % self.conf_path).encode() + b'\0']
        deadline = time.monotonic() + timeout
        sig = signal.SIGTERM
        while True:
            procs = _list_procs()
            marked = {p for p, (_, _, _, _, env) in procs.items()
                      if p not in protect and any(b'\0' + n in b'\0' + env for n in needles)}
            # The sessions of this cluster's slurmstepds hold their jobs' processes.
            sids = {procs[p][2] for p in marked
                    if procs[p][3] == 'slurmstepd' and procs[p][2] not in (0, 1, own_sid)}
            victims = [p for p, (state, _, sid, _, _) in procs.items()
                       if p not in protect and state != 'Z' and (p in marked or sid in sids)]
            if not victims:
                return
            if time.monotonic() > deadline - 2:
                sig = signal.SIGKILL
            if time.monotonic() > deadline:
                return
            for p in victims:
                try:
                    os.kill(p, sig)
                except (ProcessLookupError, PermissionError):
                    pass
            time.sleep(0.2)


def _proc_stat(pid):
    """(state, ppid, sid) from /proc/pid/stat, or None."""
    try:
        with open('/proc/%d/stat' % pid, 'rb') as f:
            data = f.read().decode('utf-8', 'replace')
    except OSError:
        return None
    fields = data[data.rindex(')') + 2:].split()
    return fields[0], int(fields[1]), int(fields[3])


def _list_procs():
    """{pid: (state, ppid, sid, comm, environ bytes)} of the processes in /proc."""
    out = {}
    for name in os.listdir('/proc'):
        if not name.isdigit():
            continue
        pid = int(name)
        st = _proc_stat(pid)
        if st is None:
            continue
        try:
            with open('/proc/%d/comm' % pid, 'rb') as f:
                comm = f.read().decode('utf-8', 'replace').strip()
            with open('/proc/%d/environ' % pid, 'rb') as f:
                env = f.read()
        except OSError:
            comm, env = '', b''
        out[pid] = (st[0], st[1], st[2], comm, env)
    return out
