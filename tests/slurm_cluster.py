"""A real one-node Slurm for the tests: munged, slurmctld and slurmd of its own, all in one directory.

Debian's Slurm 22.05 and MUNGE (``./run`` installs them): the cluster has its own MUNGE key and socket
(the machine's munged, if any, is not touched), its own ports (free ones, picked at start), its state,
spool, pid and log files in its directory, and one node (this machine, all its CPUs) in one partition,
``debug``. A client reaches it with ``SLURM_CONF`` set to its ``slurm.conf`` (:attr:`Cluster.env`).
Another test run may have a cluster of its own at the same time: nothing here looks processes up by name.

Times, measured on 2 busy cores (2026-12-24): up and idle in 0.3-0.5 s, stopped in 0.4 s; a batch job
starts about 1 s after its submission (the scheduler's tick), but no sooner than about 3 s after slurmctld
started, whatever ``batch_sched_delay``; ``sbatch --wait`` looks every 2 s, ``squeue`` in a loop sooner.
A test run killed by SIGKILL leaves its cluster running (each daemon in a session of its own, so that a
Ctrl-C reaches it only through the stop): its pids are in the folder's ``*.pid`` files.

By hand, for development::

    python -m tests.slurm_cluster /tmp/slurm     # prints the export SLURM_CONF=... line; Ctrl-C stops it
"""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

PARTITION = "debug"
START_DEADLINE_S = 20.0
"""How long the daemons have to bring the node up (0.3-0.5 s measured on 2 busy cores, 2026-12-24)."""
STOP_WAIT_S = 10.0
"""How long a daemon has to exit after SIGTERM before it is killed (slurmctld saves its state first)."""
DAEMONS = ("mungekey", "munged", "slurmctld", "slurmd")
CLIENTS = ("sinfo", "sbatch", "squeue", "scancel", "scontrol")
SOCKET_PATH_MAX = 107
"""The longest path of a Unix socket (sun_path holds 108 bytes with its NUL): munged's socket is one."""
_SBIN = ("/usr/sbin", "/sbin")
"""Where Debian puts the daemons; a non-root PATH often lacks them."""


class ClusterError(RuntimeError):
    """The cluster could not be started; the message says why, with the tail of the daemon's log."""


@dataclass
class Daemon:
    """One process this module started, and the file of what it printed (in the foreground a daemon
    prints what it logs, so this is its log; the log file proper stays in the folder)."""

    name: str
    process: subprocess.Popen
    output: Path

    def tail(self, lines: int = 15) -> str:
        """The last ``lines`` lines it printed, headed by the file's path."""
        try:
            text = self.output.read_text(errors="replace").splitlines()[-lines:]
        except FileNotFoundError:
            text = ["(nothing)"]
        return f"--- {self.output}\n" + "\n".join(text)


@dataclass
class Cluster:
    """A running one-node cluster, as :func:`one_node_slurm` yields it."""

    directory: Path
    conf: Path
    partition: str = PARTITION
    daemons: list[Daemon] = field(default_factory=list)

    @property
    def env(self) -> dict[str, str]:
        """What to merge into a client's environment (``sbatch``, ``squeue``, ...) to reach this cluster."""
        return {"SLURM_CONF": str(self.conf)}

    @property
    def pids(self) -> list[int]:
        """The process ids of the daemons it started."""
        return [d.process.pid for d in self.daemons]


def binary(name: str) -> str | None:
    """The path of a Slurm or MUNGE program, found on the PATH or in the sbin folders; None if absent."""
    path = os.pathsep.join([os.environ.get("PATH", ""), *_SBIN])
    return shutil.which(name, path=path)


def unavailable() -> str | None:
    """Why a cluster cannot be started on this machine (for a skip), or None if it can."""
    if sys.platform != "linux":
        return f"a Slurm cluster of the tests' own runs on Linux only, not {sys.platform}"
    missing = [name for name in (*DAEMONS, *CLIENTS) if binary(name) is None]
    if missing:
        return (f"Slurm or MUNGE is not installed ({', '.join(missing)} missing; ./run test installs "
                "slurmctld slurmd slurm-client munge from Debian)")
    # SlurmUser=root, SlurmdUser=root: slurmd starts each job as the user who submitted it
    if os.geteuid() != 0:
        return "a Slurm cluster of the tests' own needs root (slurmd starts jobs as their users)"
    return None


def free_ports(count: int) -> list[int]:
    """``count`` distinct TCP ports that are free now. Held open together, so they differ; another
    process may still take one before the daemon binds it (then the daemon's start fails, saying so)."""
    with contextlib.ExitStack() as stack:
        socks = [stack.enter_context(socket.socket()) for _ in range(count)]
        for sock in socks:
            sock.bind(("", 0))
        return [sock.getsockname()[1] for sock in socks]


def slurm_conf(directory: Path, host: str, cpus: int, ctld_port: int, slurmd_port: int) -> str:
    """The ``slurm.conf`` of a one-node cluster whose every file is in ``directory``."""
    d = directory
    return f"""\
# a one-node cluster of pdsim's tests (tests/slurm_cluster.py); every file of it is in this folder
ClusterName=pdsimtest
# the addresses given: the host's own name may not resolve (a container)
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={d / "munge.sock"}
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
StateSaveLocation={d / "state"}
SlurmdSpoolDir={d / "spool"}
SlurmctldPidFile={d / "slurmctld.pid"}
SlurmdPidFile={d / "slurmd.pid"}
SlurmctldLogFile={d / "slurmctld.log"}
SlurmdLogFile={d / "slurmd.log"}
# no cgroups: the tests' machine may be a container
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
SchedulerType=sched/backfill
# a batch job starts when submitted, not up to 3 s later (the default, which batches a high submit rate)
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# no mail is sent from a test (Debian's default mailer may be absent, and slurmctld says so)
MailProg=/bin/true
KillWait=5
InactiveLimit=0
MinJobAge=30
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName={PARTITION} Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def daemon_environment(conf: Path) -> dict[str, str]:
    """The daemons' environment: a PATH and this cluster's ``SLURM_CONF``, as a service manager would give
    them. Not the caller's: a test's environment carries the engine guard's report file and its
    ``PYTHONPATH`` (tests/conftest.py), which the first test to start the cluster would hand on to
    every slurmstepd; and the conf's path marks this cluster's slurmstepd (:func:`_kill_strays`)."""
    env = {"PATH": os.pathsep.join([os.environ.get("PATH", "/usr/bin:/bin"), *_SBIN]), "SLURM_CONF": str(conf)}
    if "TZ" in os.environ:  # the logs' times as the caller reads them
        env["TZ"] = os.environ["TZ"]
    return env


def _start(directory: Path, name: str, args: list[str], env: dict) -> Daemon:
    """Start ``args`` in a session of its own (a Ctrl-C of the test run reaches it only through
    :func:`_stop`), what it prints in ``name.out``."""
    output = directory / f"{name}.out"
    with open(output, "w") as out:  # the process writes to its own copy of the descriptor
        process = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                   env=env, start_new_session=True)
    return Daemon(name, process, output)


def _stop(daemons: list[Daemon]) -> None:
    """Stop the daemons, last started first: SIGTERM, then SIGKILL to one still running after
    :data:`STOP_WAIT_S`. Only these processes are signalled, through their Popen objects (which never
    signal a pid once it is reaped, so never a stranger that took the number)."""
    for daemon in reversed(daemons):
        if daemon.process.poll() is None:
            daemon.process.terminate()
        try:
            daemon.process.wait(timeout=STOP_WAIT_S)
        except subprocess.TimeoutExpired:
            daemon.process.kill()
            daemon.process.wait()


def _client(cluster_env: dict, *args: str, timeout: float = 10) -> subprocess.CompletedProcess:
    """A Slurm client command against the cluster (``args[0]`` its name), its output as text."""
    return subprocess.run([binary(args[0]) or args[0], *args[1:]], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **cluster_env})


def _cancel_jobs(cluster: Cluster) -> None:
    """Cancel the jobs still in the cluster and give them a moment to end: a job's processes belong to
    slurmstepd, not to slurmd, and would outlive the daemons."""
    with contextlib.suppress(subprocess.SubprocessError, OSError):
        if _client(cluster.env, "scancel", f"--partition={cluster.partition}").returncode != 0:
            return
        deadline = time.monotonic() + STOP_WAIT_S
        while time.monotonic() < deadline:
            jobs = _client(cluster.env, "squeue", "-h", "-o", "%i", "-t", "PENDING,RUNNING,COMPLETING")
            if jobs.returncode != 0 or not jobs.stdout.strip():
                return
            time.sleep(0.2)


def _proc(pid: str, name: str) -> bytes:
    """``/proc/PID/NAME``; empty if the process is gone or not ours to read."""
    try:
        return Path(f"/proc/{pid}/{name}").read_bytes()
    except OSError:
        return b""


def _session(pid: str) -> int | None:
    """The session id of a process (field 6 of ``/proc/PID/stat``, after the parenthesised name)."""
    stat = _proc(pid, "stat")
    fields = stat[stat.rfind(b")") + 2:].split()
    return int(fields[3]) if len(fields) > 3 else None


def _kill_strays(conf: Path) -> list[int]:
    """SIGKILL what is left of this cluster's jobs, if they could not be cancelled (slurmctld gone), and
    wait for it to end: each slurmstepd carrying this cluster's ``SLURM_CONF`` (slurmd passes on its
    environment, and the conf's path is this cluster's own), and its job's processes, in the session
    slurmd gave it. Returns the pids killed."""
    mark = b"SLURM_CONF=" + os.fsencode(conf)
    pids = [p for p in os.listdir("/proc") if p.isdigit()]
    steps = [p for p in pids if _proc(p, "comm").strip() == b"slurmstepd"
             and mark in _proc(p, "environ").split(b"\0")]
    sessions = {_session(p) for p in steps} - {None, os.getsid(0)}
    killed: dict[int, int] = {}  # pid: its pidfd
    for pid in (p for p in pids if sessions and _session(p) in sessions):
        try:
            # a pidfd names this very process: the number cannot pass to a stranger between check and kill
            fd = os.pidfd_open(int(pid))
        except OSError:
            continue
        try:
            if _session(pid) in sessions:
                signal.pidfd_send_signal(fd, signal.SIGKILL)
                killed[int(pid)] = fd
                continue
        except OSError:
            pass
        os.close(fd)
    # a pidfd is readable once its process has exited; SIGKILL takes effect when the process next runs
    deadline = time.monotonic() + STOP_WAIT_S
    waiting = list(killed.values())
    while waiting and (left := deadline - time.monotonic()) > 0:
        ended, _, _ = select.select(waiting, [], [], left)
        waiting = [fd for fd in waiting if fd not in ended]
    for fd in killed.values():
        os.close(fd)
    return sorted(killed)


def _wait_for(what: str, ready, daemons: list[Daemon], deadline: float) -> None:
    """Poll ``ready()`` until it is true; raise :class:`ClusterError` with the logs if a daemon exits
    meanwhile or the deadline passes."""
    while True:
        for daemon in daemons:
            if daemon.process.poll() is not None:
                raise ClusterError(f"{daemon.name} exited with status {daemon.process.returncode} while "
                                   f"waiting for {what}:\n{daemon.tail()}")
        if ready():
            return
        if time.monotonic() > deadline:
            tails = "\n".join(d.tail() for d in daemons)
            raise ClusterError(f"no {what} within {START_DEADLINE_S:.0f} s:\n{tails}")
        time.sleep(0.1)


def _controller_up(env: dict) -> bool:
    """Whether ``scontrol ping`` reaches this cluster's slurmctld. Not a connect to its port: a stranger
    may hold the port (slurmctld then exits), and ``sinfo`` retries for 9 s where ping answers at once."""
    try:
        out = _client(env, "scontrol", "ping", timeout=2)
    except subprocess.TimeoutExpired:  # something that is not slurmctld answers on the port
        return False
    return out.returncode == 0 and "is UP" in out.stdout


def _node_idle(env: dict) -> bool:
    """Whether ``sinfo`` says the node is idle (registered, responding, no job)."""
    try:
        out = _client(env, "sinfo", "-h", "-o", "%t", timeout=5)
    except subprocess.TimeoutExpired:
        return False
    return out.returncode == 0 and out.stdout.split() == ["idle"]


@contextlib.contextmanager
def one_node_slurm(directory: Path) -> Iterator[Cluster]:
    """A one-node Slurm cluster in ``directory`` (made if missing), up and idle, for the ``with`` block's
    time; on leaving it, also by an exception, its jobs are cancelled and the processes it started
    stopped. Raises :class:`ClusterError` (with the reason, or the tail of the failed daemon's log) if it
    cannot start."""
    if (reason := unavailable()) is not None:
        raise ClusterError(reason)
    directory = Path(directory).resolve()
    sock = directory / "munge.sock"
    if len(str(sock)) > SOCKET_PATH_MAX:
        raise ClusterError(f"the folder's path is too long for munged's socket ({len(str(sock))} > "
                           f"{SOCKET_PATH_MAX} characters): {sock}")
    for sub in ("state", "spool"):
        (directory / sub).mkdir(parents=True, exist_ok=True)
    conf = directory / "slurm.conf"
    host = socket.gethostname().split(".")[0]  # Slurm's node name is the short host name
    ctld_port, slurmd_port = free_ports(2)
    conf.write_text(slurm_conf(directory, host, os.cpu_count() or 1, ctld_port, slurmd_port))
    key = directory / "munge.key"
    made = subprocess.run([binary("mungekey"), "-c", "-f", "-k", str(key), "-b", "1024"],
                          capture_output=True, text=True)
    if made.returncode != 0:
        raise ClusterError(f"mungekey failed (status {made.returncode}): {made.stderr.strip()}")
    env = daemon_environment(conf)
    cluster = Cluster(directory, conf)
    deadline = time.monotonic() + START_DEADLINE_S
    try:
        # -f: munged runs despite the key's folder being under a world-writable /tmp
        cluster.daemons.append(_start(directory, "munged", [
            binary("munged"), "-F", "-f", f"--socket={sock}", f"--key-file={key}",
            f"--log-file={directory / 'munged.log'}", f"--pid-file={directory / 'munged.pid'}",
            f"--seed-file={directory / 'munged.seed'}"], env))
        _wait_for("munged's socket", sock.exists, cluster.daemons, deadline)
        cluster.daemons.append(_start(directory, "slurmctld", [binary("slurmctld"), "-D", "-f", str(conf)], env))
        _wait_for(f"slurmctld on port {ctld_port}", lambda: _controller_up(cluster.env), cluster.daemons, deadline)
        cluster.daemons.append(_start(directory, "slurmd", [binary("slurmd"), "-D", "-f", str(conf)], env))
        _wait_for(f"node {host} idle", lambda: _node_idle(cluster.env), cluster.daemons, deadline)
        yield cluster
    finally:
        if any(d.name == "slurmctld" and d.process.poll() is None for d in cluster.daemons):
            _cancel_jobs(cluster)
        _stop(cluster.daemons)
        _kill_strays(conf)


def main(argv: list[str]) -> int:
    """``python -m tests.slurm_cluster DIR``: a cluster in DIR until Ctrl-C."""
    if len(argv) != 1:
        print("usage: python -m tests.slurm_cluster DIR", file=sys.stderr)
        return 2
    # SIGTERM too ends the with block (as Ctrl-C does), so that the daemons are stopped
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    start = time.monotonic()
    try:
        with one_node_slurm(Path(argv[0])) as cluster:
            print(f"one-node Slurm up in {time.monotonic() - start:.1f} s, pids {cluster.pids}; in another shell:")
            print(f"export SLURM_CONF={cluster.conf}", flush=True)
            print("Ctrl-C stops it", file=sys.stderr)
            with contextlib.suppress(KeyboardInterrupt):
                while True:
                    time.sleep(3600)
    except ClusterError as error:
        print(f"cannot start the cluster: {error}", file=sys.stderr)
        return 1
    print("stopped", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
