"""A real single-node SLURM cluster in a scratch directory, for the cluster tests.

Brings up, as background processes of the caller, with every piece of state
(configs, keys, sockets, spool, logs, database) under one directory:

    munged      its own key and socket
    mariadbd    its own data directory and socket, TCP on 127.0.0.1 only
    slurmdbd    accounting, on 127.0.0.1
    slurmctld   the controller, on 127.0.0.1
    slurmd      one node named after this host, 2 CPUs

and stops them by PID (SIGTERM, then SIGKILL) in reverse order.  The clients
(sbatch, squeue, sacct, srun, ...) find the cluster through SLURM_CONF, and
`Cluster.env()` returns an environment with it set.

Needs the Debian packages slurm-wlm, slurmdbd, mariadb-server and munge
(`make system-deps`), and root (slurmd runs jobs as their user).

By hand:  python tests/cluster/slurm_cluster.py up DIR   (prints the SLURM_CONF to export)
          python tests/cluster/slurm_cluster.py down DIR
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

PROGRAMS = ["munged", "mungekey", "mariadbd", "mariadb-install-db", "mariadb", "slurmdbd",
            "slurmctld", "slurmd", "sbatch", "squeue", "sacct", "sacctmgr", "sinfo", "srun",
            "scontrol", "scancel"]
PACKAGES = "slurm-wlm slurmdbd mariadb-server munge"
CLUSTER = "demtriaxtest"
ACCOUNT = "demtriax"
PARTITION = "debug"
CPUS = 2


class ClusterError(RuntimeError):
    """The cluster could not be brought up; the message names the daemon and its log."""


def missing_programs() -> list[str]:
    """Programs of the SLURM/MariaDB/munge packages not found on PATH (or in /usr/sbin)."""
    path = os.environ.get("PATH", "") + os.pathsep + "/usr/sbin" + os.pathsep + "/sbin"
    return [p for p in PROGRAMS if shutil.which(p, path=path) is None]


def _which(prog: str) -> str:
    path = os.environ.get("PATH", "") + os.pathsep + "/usr/sbin" + os.pathsep + "/sbin"
    found = shutil.which(prog, path=path)
    if not found:
        raise ClusterError(f"'{prog}' not found: install {PACKAGES} (make system-deps)")
    return found


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now (so that parallel test runs do not collide)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _tail(path: Path, n: int = 15) -> str:
    try:
        return "\n".join(Path(path).read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return "(no log)"


class Cluster:
    def __init__(self, root: Path):
        self.root = Path(root).resolve()
        self.etc = self.root / "etc"
        self.log = self.root / "log"
        self.run = self.root / "run"
        self.procs: dict[str, subprocess.Popen] = {}
        self.pids: dict[str, int] = {}
        self.hostname = socket.gethostname().split(".")[0]
        self.munge_socket = self.run / "munge.socket"
        self.db_socket = self.run / "mysqld.sock"
        self.slurm_conf = self.etc / "slurm.conf"

    # ------------------------------------------------------------ environment
    def env(self, base: dict | None = None) -> dict:
        """An environment for SLURM clients (and snakemake) that talks to this cluster."""
        env = dict(os.environ if base is None else base)
        for k in [k for k in env if k.startswith(("SLURM_", "SBATCH_", "SRUN_"))]:
            del env[k]
        env["SLURM_CONF"] = str(self.slurm_conf)
        return env

    def client(self, *args: str, check: bool = True, timeout: float = 30) -> str:
        proc = subprocess.run([_which(args[0]), *args[1:]], capture_output=True, text=True,
                              env=self.env(), timeout=timeout)
        if check and proc.returncode != 0:
            raise ClusterError(f"{' '.join(args)} failed ({proc.returncode}): "
                               f"{proc.stderr.strip() or proc.stdout.strip()}")
        return proc.stdout

    # ------------------------------------------------------------ processes
    def _start(self, name: str, cmd: list[str], env: dict | None = None) -> None:
        out = open(self.log / f"{name}.out", "ab")
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                env=env or self.env(), start_new_session=True)
        out.close()
        self.procs[name] = proc
        self.pids[name] = proc.pid
        self._save_pids()

    def _save_pids(self) -> None:
        (self.run / "pids.json").write_text(json.dumps(self.pids, indent=1))

    def _wait_for(self, name: str, ok, what: str, timeout: float = 30.0,
                  log: Path | None = None) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            proc = self.procs.get(name)
            if proc is not None and proc.poll() is not None:
                raise ClusterError(f"{name} exited ({proc.returncode}) before {what}:\n"
                                   + _tail(log or self.log / f"{name}.out"))
            try:
                if ok():
                    return
            except (OSError, subprocess.SubprocessError, ClusterError):
                pass
            time.sleep(0.1)
        raise ClusterError(f"{name}: no {what} within {timeout:.0f} s:\n"
                           + _tail(log or self.log / f"{name}.out"))

    # ------------------------------------------------------------ bring-up
    def start(self) -> "Cluster":
        missing = missing_programs()
        if missing:
            raise ClusterError(f"missing programs {missing}: install the Debian packages "
                               f"{PACKAGES} (make system-deps)")
        if os.geteuid() != 0:
            raise ClusterError("the test cluster's slurmd must run as root")
        for d in (self.etc, self.log, self.run, self.root / "munge", self.root / "spool" / "ctld",
                  self.root / "spool" / "d", self.root / "mysql"):
            d.mkdir(parents=True, exist_ok=True)
        os.chmod(self.root, 0o755)
        if len(str(self.munge_socket)) > 100:      # sun_path holds 108 bytes
            raise ClusterError(f"state folder {self.root} is too deep for a Unix socket path; "
                               "give a shorter one (pytest --basetemp)")
        try:
            self._start_munge()
            self._start_mariadb()
            self._write_slurm_conf()
            self._start_slurmdbd()
            self._start_slurmctld()
            self._start_slurmd()
        except BaseException:
            self.stop()
            raise
        return self

    def _start_munge(self) -> None:
        key = self.root / "munge" / "munge.key"
        subprocess.run([_which("mungekey"), "--create", "--force", "--keyfile", str(key)],
                       check=True, capture_output=True)
        os.chmod(key, 0o600)
        self._start("munged", [
            _which("munged"), "--foreground", "--force", f"--socket={self.munge_socket}",
            f"--key-file={key}", f"--log-file={self.log / 'munged.log'}",
            f"--pid-file={self.run / 'munged.pid'}", f"--seed-file={self.root / 'munge' / 'seed'}",
            "--num-threads=2"])
        self._wait_for("munged", self.munge_socket.exists, "socket", log=self.log / "munged.log")

    def _start_mariadb(self) -> None:
        data = self.root / "mysql" / "data"
        self.db_port = free_port()
        if not (data / "mysql").exists():
            proc = subprocess.run(
                [_which("mariadb-install-db"), "--no-defaults", f"--datadir={data}", "--user=root",
                 "--auth-root-authentication-method=socket", "--skip-test-db",
                 "--skip-name-resolve"],
                capture_output=True, text=True)
            if proc.returncode != 0:
                raise ClusterError(f"mariadb-install-db failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
        self._start("mariadbd", [
            _which("mariadbd"), "--no-defaults", f"--datadir={data}", f"--socket={self.db_socket}",
            f"--port={self.db_port}", "--bind-address=127.0.0.1", "--user=root",
            f"--pid-file={self.run / 'mariadbd.pid'}", f"--log-error={self.log / 'mariadbd.log'}",
            "--skip-name-resolve", "--innodb-use-native-aio=0", "--innodb-buffer-pool-size=32M",
            "--performance-schema=OFF", "--skip-log-bin"])
        self._wait_for("mariadbd", lambda: self._sql("SELECT 1") is not None, "SQL answer",
                       log=self.log / "mariadbd.log")
        self._sql("CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY 'slurm'; "
                  "GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1'; FLUSH PRIVILEGES;",
                  check=True)

    def _sql(self, statement: str, check: bool = False):
        proc = subprocess.run([_which("mariadb"), "--no-defaults", f"--socket={self.db_socket}",
                               "-uroot", "-e", statement], capture_output=True, text=True,
                              timeout=20)
        if proc.returncode != 0:
            if check:
                raise ClusterError(f"SQL failed: {statement}: {proc.stderr.strip()}")
            return None
        return proc.stdout

    def _write_slurm_conf(self) -> None:
        self.dbd_port = free_port()
        self.ctld_port = free_port()
        self.d_port = free_port()
        authinfo = f"AuthInfo=socket={self.munge_socket}"
        (self.etc / "plugstack.conf").write_text("")
        mem_mb = int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20 * 0.8)
        self.node_mem_mb = mem_mb
        self.slurm_conf.write_text(f"""\
# written by tests/cluster/slurm_cluster.py
ClusterName={CLUSTER}
SlurmctldHost={self.hostname}(127.0.0.1)
SlurmctldPort={self.ctld_port}
SlurmdPort={self.d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
{authinfo}
StateSaveLocation={self.root / 'spool' / 'ctld'}
SlurmdSpoolDir={self.root / 'spool' / 'd'}
SlurmctldPidFile={self.run / 'slurmctld.pid'}
SlurmdPidFile={self.run / 'slurmd.pid'}
SlurmctldLogFile={self.log / 'slurmctld.log'}
SlurmdLogFile={self.log / 'slurmd.log'}
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig={self.etc / 'plugstack.conf'}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
MinJobAge=300
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=30
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=30
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=127.0.0.1
AccountingStoragePort={self.dbd_port}
AccountingStoragePass={self.munge_socket}
JobCompType=jobcomp/none
NodeName={self.hostname} NodeAddr=127.0.0.1 CPUs={CPUS} RealMemory={mem_mb} State=UNKNOWN
PartitionName={PARTITION} Nodes={self.hostname} Default=YES MaxTime=INFINITE State=UP
""")
        dbd = self.etc / "slurmdbd.conf"
        dbd.write_text(f"""\
# written by tests/cluster/slurm_cluster.py
AuthType=auth/munge
{authinfo}
DbdHost=localhost
DbdAddr=127.0.0.1
DbdPort={self.dbd_port}
SlurmUser=root
PidFile={self.run / 'slurmdbd.pid'}
LogFile={self.log / 'slurmdbd.log'}
DebugLevel=info
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort={self.db_port}
StorageUser=slurm
StoragePass=slurm
StorageLoc=slurm_acct_db
""")
        os.chmod(dbd, 0o600)

    def _port_open(self, port: int) -> bool:
        with socket.socket() as s:
            s.settimeout(0.5)
            return s.connect_ex(("127.0.0.1", port)) == 0

    def _start_slurmdbd(self) -> None:
        self._start("slurmdbd", [_which("slurmdbd"), "-D"])
        self._wait_for("slurmdbd", lambda: self._port_open(self.dbd_port), "listening port",
                       timeout=60, log=self.log / "slurmdbd.log")
        # the cluster, an account and this user in it: jobs can be submitted with -A
        user = os.environ.get("USER") or "root"
        self._wait_for("slurmdbd", lambda: self.client("sacctmgr", "-i", "add", "cluster", CLUSTER,
                                                        check=False) is not None
                       and CLUSTER in self.client("sacctmgr", "-n", "-P", "list", "cluster",
                                                  "format=cluster"),
                       "cluster registration", log=self.log / "slurmdbd.log")
        self.client("sacctmgr", "-i", "add", "account", ACCOUNT, f"cluster={CLUSTER}",
                    "description=demtriax tests", "organization=demtriax", check=False)
        self.client("sacctmgr", "-i", "add", "user", user, f"account={ACCOUNT}",
                    f"cluster={CLUSTER}", check=False)

    def _start_slurmctld(self) -> None:
        self._start("slurmctld", [_which("slurmctld"), "-D", "-i"])
        self._wait_for("slurmctld", lambda: self.client("scontrol", "ping", check=False,
                                                        timeout=5).find("UP") >= 0,
                       "answer to scontrol ping", log=self.log / "slurmctld.log")

    def _start_slurmd(self) -> None:
        self._start("slurmd", [_which("slurmd"), "-D", "-N", self.hostname])

        def idle() -> bool:
            state = self.client("sinfo", "-h", "-N", "-o", "%t", check=False, timeout=5).strip()
            return state in ("idle", "mix", "alloc")

        self._wait_for("slurmd", idle, "idle node", timeout=60, log=self.log / "slurmd.log")

    # ------------------------------------------------------------ teardown
    def stop(self) -> None:
        """Cancel what is left, then stop every daemon by its PID, last started first."""
        if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            try:
                self.client("scancel", "--full", "-u", os.environ.get("USER") or "root",
                            check=False, timeout=10)
            except (OSError, subprocess.SubprocessError):
                pass
        for name in reversed(list(self.procs)):
            _terminate(self.procs[name])
        self.procs.clear()
        (self.run / "pids.json").unlink(missing_ok=True)

    def __enter__(self) -> "Cluster":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _terminate(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    if proc.poll() is not None:
        return
    try:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=timeout)
    except ProcessLookupError:
        pass


def _stop_by_pidfile(root: Path) -> None:
    """Stop daemons started by `up` in another process: by the PIDs it saved."""
    pids = json.loads((Path(root) / "run" / "pids.json").read_text())
    for name, pid in reversed(list(pids.items())):
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            continue
        for _ in range(100):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            os.kill(pid, signal.SIGKILL)
        print(f"stopped {name} ({pid})")
    (Path(root) / "run" / "pids.json").unlink()


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("up", "down"):
        sys.exit(__doc__)
    root = Path(sys.argv[2])
    if sys.argv[1] == "up":
        c = Cluster(root)
        t0 = time.monotonic()
        c.start()
        print(f"up in {time.monotonic() - t0:.1f} s; PIDs {c.pids}\nexport SLURM_CONF={c.slurm_conf}")
        # leave the daemons running; `down` stops them by the PIDs in run/pids.json
        for p in c.procs.values():
            p.returncode = 0  # do not let Popen.__del__ warn; the daemons live on
    else:
        _stop_by_pidfile(root)
