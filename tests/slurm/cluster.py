"""A one-node Slurm cluster in a temporary directory, for the slurm tests: munged,
slurmctld and slurmd started in the foreground as children of this process (root), with a
generated slurm.conf (CPUs=2, proctrack/linuxproc, task/none, select/cons_tres), and stopped
by their pids. Clients find it through SLURM_CONF (env()).

  with Cluster() as c:                       # raises Unavailable if the daemons are missing
      subprocess.run(["sbatch", "--wrap", "true"], env=c.env())
"""
import os, shutil, socket, subprocess, tempfile, time

DAEMONS = ("munged", "slurmctld", "slurmd")


class Unavailable(Exception):
    pass


def find(name):
    return shutil.which(name) or shutil.which(name, path="/usr/sbin:/sbin:/usr/bin")


def remove_tree(path):
    """Removes `path`, again while processes that are still ending (a job step, a daemon)
    write into it, so that no test directory stays behind in /tmp."""
    for _ in range(50):
        shutil.rmtree(path, ignore_errors=True)
        if not os.path.exists(path):
            return
        time.sleep(0.2)
    print("cluster: could not remove", path)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    def __init__(self, cpus=2, node="gwrl1", keep=False):
        missing = [d for d in DAEMONS if not find(d)]
        if missing:
            raise Unavailable("not installed: " + ", ".join(missing))
        if os.geteuid() != 0:
            raise Unavailable("the test cluster's slurmd needs root")
        self.cpus, self.node, self.keep = cpus, node, keep
        self.procs = []

    def __enter__(self):
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def env(self):
        e = dict(os.environ)
        e["SLURM_CONF"] = self.conf
        return e

    def start(self):
        self.dir = tempfile.mkdtemp(prefix="gwrl-slurm-")
        os.chmod(self.dir, 0o755)
        for d in ("munge", "state", "spool", "log"):
            os.makedirs(self.path(d), mode=0o755)
        key = self.path("munge", "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        sock = self.path("munge", "munge.socket")
        self.spawn("munged", [find("munged"), "-F", "--force", "--socket", sock, "--key-file", key,
                              "--pid-file", self.path("munge", "munged.pid"),
                              "--seed-file", self.path("munge", "munged.seed"),
                              "--log-file", self.path("log", "munged.log")])
        self.wait_for(lambda: os.path.exists(sock), "munged's socket")
        host = socket.gethostname().split(".")[0]
        self.conf = self.path("slurm.conf")
        with open(self.conf, "w") as f:
            f.write(f"""ClusterName=gwrltest
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={sock}
SlurmUser=root
SlurmdUser=root
StateSaveLocation={self.path('state')}
SlurmdSpoolDir={self.path('spool')}
SlurmctldPidFile={self.path('slurmctld.pid')}
SlurmdPidFile={self.path('slurmd.pid')}
SlurmctldLogFile={self.path('log', 'slurmctld.log')}
SlurmdLogFile={self.path('log', 'slurmd.log')}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
KillWait=5
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} State=UNKNOWN
PartitionName=debug Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
""")
        self.spawn("slurmctld", [find("slurmctld"), "-D", "-i", "-f", self.conf])
        self.spawn("slurmd", [find("slurmd"), "-D", "-f", self.conf, "-N", self.node])
        self.wait_for(self.node_idle, "the node to be idle", timeout=60)

    def spawn(self, name, argv):
        log = open(self.path("log", name + ".out"), "w")
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=self.env_for_daemons(),
                             start_new_session=True)
        self.procs.append((name, p))

    def env_for_daemons(self):
        e = dict(os.environ)
        if hasattr(self, "conf"):
            e["SLURM_CONF"] = self.conf
        return e

    def node_idle(self):
        for name, p in self.procs:
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited with {p.returncode}: {self.logs()}")
        r = subprocess.run(["sinfo", "-h", "-N", "-o", "%t"], env=self.env(),
                           capture_output=True, text=True)
        return r.returncode == 0 and r.stdout.strip() == "idle"

    def wait_for(self, cond, what, timeout=30):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if cond():
                return
            time.sleep(0.2)
        raise RuntimeError(f"timed out waiting for {what}: {self.logs()}")

    def logs(self):
        out = []
        for f in sorted(os.listdir(self.path("log"))):
            with open(self.path("log", f), errors="replace") as fh:
                out.append(f"--- {f}\n" + fh.read()[-1500:])
        return "\n".join(out)

    def stop(self):
        """Stops the daemons by pid (TERM, then KILL), slurmd first, and removes the directory."""
        for name, p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        self.procs = []
        if getattr(self, "dir", None) and not self.keep:
            remove_tree(self.dir)
