"""Runs of a campaign launched as MPI jobs: ``sweep ... ranks=K launcher='mpiexec -n {ranks}'``.

With ``ranks=1`` (the default) a worker runs each run in its own process, as always, and
nothing here is used. With ``ranks=K > 1`` the worker starts each run as a subprocess under
the launcher,

    <launcher with {ranks} = K> <this python> -m gridisc <the run's words> outdir=... ,

waits for it, and turns its ending into the worker's result, so that everything the runner
promises holds for it (:mod:`gridisc.campaign.runner`):

- the run's directory lock: the worker takes it for its checks (reuse, the checkpoint to
  continue), lets it go just before the launch (the run's rank 0 takes it, and the campaign's
  own lock keeps every other sweep out meanwhile), and takes it again after the launch ends;
- the exit status says how it went: 0 ``ok`` (its ``summary.json``), 130 stopped with a
  checkpoint (``interrupted``), 2, 3 or 4 the run's one-line error (``error: ...`` on its
  stderr), anything else that line or the status; the launcher's output goes to
  ``<run>/launch.log``;
- a signal to the worker (the campaign's SIGTERM, or SIGINT, SIGHUP) is passed to the launcher
  once, as SIGTERM: MPICH's ``mpiexec`` and Slurm's ``srun`` pass it on to every rank, which
  stop after the same step with a checkpoint and exit 130. The launcher runs in a session of
  its own, so a Ctrl-C at the terminal reaches it only through the worker (never twice), and it
  gets SIGTERM from the kernel if its worker dies (``PR_SET_PDEATHSIG`` on Linux): no MPI run
  outlives its worker. A launcher still running ``KILL_AFTER_S`` after that SIGTERM (a rank
  that ignores it, or hangs in a collective because another rank died) is sent SIGKILL, with
  its process group and every process below it; the run ends ``interrupted`` and a resume continues it from its
  last complete checkpoint (checkpoints are written to a temporary name and renamed).

Before any run starts (:func:`check_launch`): the launcher's command exists, its template
names ``{ranks}`` and nothing else, and on the local engine it starts one MPI job of K
processes (one short launch of ``python -c``: a launcher of another MPI than mpi4py's starts K
single-process jobs, which is said). ``workers x ranks x run.threads`` must fit the cores:
those of this machine, or the allocation's tasks (``SLURM_NTASKS``) for an ``srun`` launcher
inside a Slurm job; a sweep that does not fit is refused (an MPI rank without a core of its
own stalls every other rank of its run at each step).
"""
from __future__ import annotations

import dataclasses
import json
import os
import re
import shlex
import shutil
import signal
import string
import subprocess
import sys
import time
from pathlib import Path

from gridisc.errors import ConfigError, GridiscError, OutputError, PhysicalStateError

#: the default launcher: MPICH's (or Open MPI's) mpiexec; the one beside this interpreter
#: (the mpich wheel's, matching mpi4py) is used when it is there
DEFAULT_LAUNCHER = "mpiexec -n {ranks}"
LOG = "launch.log"                  # the launcher's stdout and stderr, in the run's directory
PREFLIGHT_TIMEOUT_S = 120.0
POLL_S = 0.2
#: seconds a launcher may take after its SIGTERM (every rank's checkpoint and summary) before
#: it and its process group are sent SIGKILL
KILL_AFTER_S = 300.0
# what the launcher's ranks must not inherit from a launch the campaign itself runs in
_LAUNCH_ENV = ("PMI_", "PMIX_", "OMPI_")
_STATUS = {2: ConfigError, 3: PhysicalStateError, 4: OutputError}


@dataclasses.dataclass(frozen=True)
class Launch:
    """How a campaign's runs are launched: ``ranks`` MPI processes each, under ``launcher``
    (a command template with ``{ranks}``)."""
    ranks: int
    launcher: str = DEFAULT_LAUNCHER

    def prefix(self) -> list[str]:
        words = shlex.split(self.launcher.format(ranks=self.ranks))
        if self.launcher == DEFAULT_LAUNCHER:
            here = Path(sys.executable).parent / words[0]
            if here.exists():
                words[0] = str(here)
        return words

    def command(self, words) -> list[str]:
        return [*self.prefix(), sys.executable, "-m", "gridisc", *words]

    def describe(self) -> str:
        return f"each run under `{self.launcher.format(ranks=self.ranks)}`"


def parse_launch(ranks: str, launcher: str | None, where: str) -> Launch | None:
    """The ``ranks=`` and ``launcher=`` words: None for ranks=1 (runs in their workers)."""
    try:
        n = int(ranks)
    except (TypeError, ValueError):
        n = 0
    if n < 1:
        raise ConfigError(f"{where}: ranks={ranks!r} must be an integer >= 1 (the MPI ranks "
                          f"of each run)")
    if n == 1:
        if launcher is not None:
            raise ConfigError(f"{where}: launcher= goes with ranks=K > 1 (with ranks=1 each "
                              f"run runs in its worker, launched by nothing)")
        return None
    text = DEFAULT_LAUNCHER if launcher is None else launcher
    try:
        names = {f for _, f, _, _ in string.Formatter().parse(text) if f is not None}
        if names == {"ranks"}:
            words = shlex.split(text.format(ranks=n))
    except ValueError as exc:
        raise ConfigError(f"{where}: launcher={text!r} is not a command template "
                          f"({exc}); write it as e.g. launcher='srun -n {{ranks}}'") from None
    if names != {"ranks"}:
        raise ConfigError(f"{where}: launcher={text!r} must name the rank count as {{ranks}} "
                          f"and nothing else in braces, e.g. launcher='mpiexec -n {{ranks}}'")
    if not words:
        raise ConfigError(f"{where}: launcher= is empty")
    return Launch(n, text)


def cores_here() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not Linux
        return os.cpu_count() or 1


def capacity(launch: Launch, environ=None) -> tuple[int | None, str]:
    """The cores the launched runs share and what they are: this machine's, or the Slurm
    allocation's tasks for ``srun`` inside a job; (None, why) where no one count applies
    (``srun`` outside a job allocates its own)."""
    env = os.environ if environ is None else environ
    if Path(launch.prefix()[0]).name == "srun":
        if env.get("SLURM_JOB_ID") and env.get("SLURM_NTASKS"):
            what = f"the {env['SLURM_NTASKS']} tasks of Slurm job {env['SLURM_JOB_ID']}"
            return int(env["SLURM_NTASKS"]), what
        return None, "srun outside a Slurm job allocates each run its own"
    n = cores_here()
    return n, f"the {n} cores of this machine"


def check_capacity(launch: Launch, slots: int, threads: int, where: str, environ=None) -> None:
    """``slots`` runs at once of ``launch.ranks`` ranks of ``threads`` threads must fit."""
    top, what = capacity(launch, environ)
    need = slots * launch.ranks * threads
    if top is None or need <= top:
        return
    fit = max(0, top // (launch.ranks * threads))
    advice = (f"lower workers= to {fit}" if fit >= 1 else
              f"lower ranks= to at most {max(1, top // threads)}")
    raise ConfigError(
        f"{where}: workers={slots} x ranks={launch.ranks} x run.threads={threads} needs "
        f"{need} cores at once, more than {what}: {advice} (an MPI rank without a core of "
        f"its own stalls every rank of its run at each step)")


def _clean_env() -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(_LAUNCH_ENV)}
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    return env


def check_launcher(launch: Launch, where: str, local: bool) -> None:
    """The launcher's command exists; on the local engine, it starts one MPI job of
    ``ranks`` processes that sees itself as such (a short ``python -c``)."""
    exe = launch.prefix()[0]
    if shutil.which(exe) is None:
        raise ConfigError(f"{where}: launcher={launch.launcher!r}: {exe} is not a command "
                          f"here (not on PATH)")
    if not local:
        return
    # rank 0 of each job says its size (one line: the ranks' own lines may interleave)
    probe = ("from mpi4py import MPI; c = MPI.COMM_WORLD; n = len(set(c.gather(c.Get_rank())"
             " or [])); c.Get_rank() or print(f'gridisc-job-size={c.Get_size()}', flush=True)")
    cmd = [*launch.prefix(), sys.executable, "-c", probe]
    try:
        p = subprocess.run(cmd, env=_clean_env(), capture_output=True, text=True, check=False,
                           timeout=PREFLIGHT_TIMEOUT_S, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise ConfigError(f"{where}: launcher={launch.launcher!r} did not start a "
                          f"{launch.ranks}-rank job within {PREFLIGHT_TIMEOUT_S:g} s") from None
    except OSError as exc:
        raise ConfigError(f"{where}: launcher={launch.launcher!r} cannot start: "
                          f"{exc.strerror}") from None
    if p.returncode != 0:
        said = _first_line(p.stderr) or _first_line(p.stdout) or f"exit status {p.returncode}"
        raise ConfigError(f"{where}: launcher={launch.launcher!r} failed to start "
                          f"{launch.ranks} ranks of python -c: {said}")
    sizes = [int(n) for n in re.findall(r"gridisc-job-size=(\d+)", p.stdout)]
    if sizes != [launch.ranks]:
        raise ConfigError(f"{where}: launcher={launch.launcher!r} started {len(sizes)} MPI "
                          f"job(s) of {', '.join(map(str, sizes)) or 'no'} rank(s), not one job "
                          f"of {launch.ranks}: its MPI is not the one mpi4py was built against "
                          f"(use the launcher of that MPI)")


def _first_line(text: str) -> str:
    return next((ln.strip() for ln in (text or "").splitlines() if ln.strip()), "")


def _said(log_text: str, prefix: str) -> str | None:
    """The first line of the run's output that starts with ``prefix``, without it."""
    for ln in log_text.splitlines():
        if ln.startswith(prefix):
            return ln[len(prefix):].strip()
    return None


def _die_with_parent():
    """In the launcher's process before it starts: SIGTERM when its worker dies (Linux)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _wait(proc: subprocess.Popen, stop) -> tuple[bool, bool]:
    """Wait for the launcher; a signal noted by ``stop`` is passed to it once, as SIGTERM, and
    SIGKILL goes to its process group (it runs in a session of its own) if it is still running
    ``KILL_AFTER_S`` later, and to every process below it. Returns (whether SIGTERM was
    sent, whether SIGKILL was)."""
    sent_at = None
    while True:
        try:
            proc.wait(timeout=POLL_S)
            return sent_at is not None, False
        except subprocess.TimeoutExpired:
            pass
        if stop.signal and sent_at is None:
            proc.send_signal(signal.SIGTERM)
            sent_at = time.monotonic()
        elif sent_at is not None and time.monotonic() - sent_at > KILL_AFTER_S:
            _kill_tree(proc)
            return True, True


def _descendants(pid: int) -> list[int]:
    """Every live process below ``pid``, from /proc (Linux; elsewhere none)."""
    parent: dict[int, int] = {}
    try:
        entries = [d for d in os.listdir("/proc") if d.isdigit()]
    except OSError:
        return []
    for d in entries:
        try:
            with open(f"/proc/{d}/stat") as f:
                parent[int(d)] = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            pass
    out: list[int] = []
    frontier = {pid}
    while frontier:
        frontier = {p for p, pp in parent.items() if pp in frontier} - set(out)
        out.extend(frontier)
    return out


def _kill_tree(proc: subprocess.Popen) -> None:
    """SIGKILL to the launcher, its process group and every process below it (MPICH's hydra
    starts each rank in a session of its own, which the group does not reach). The tree is
    read first, while the ranks still have the launcher's processes as their parents."""
    below = _descendants(proc.pid)
    for kill, pid in [(os.killpg, proc.pid)] + [(os.kill, p) for p in below]:
        try:
            kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    proc.kill()
    proc.wait()


def run_launched(words: list[str], *, out: Path, launch: Launch, version: str, lock) -> dict:
    """One run under the launcher: its summary, or the error its ending means (a stop with a
    checkpoint: KeyboardInterrupt, as :func:`gridisc.run` raises it). ``lock`` is the run
    directory's lock the worker holds: let go during the launch, held again after it."""
    from gridisc.engine.signals import SignalStop
    cmd = launch.command(words)
    log_path = out / LOG
    with SignalStop(what=f"the launched run {out.name}",
                    doing="saves its checkpoint (its launcher was sent SIGTERM)") as stop:
        if stop.signal:
            raise KeyboardInterrupt(f"stopped by {stop.signal} before its launch")
        try:
            fh = open(log_path, "a")
            start = fh.tell()
            fh.write(f"# {time.strftime('%Y-%m-%d %H:%M:%S')}: {shlex.join(cmd)}\n")
            fh.flush()
        except OSError as exc:
            raise OutputError(f"{log_path} cannot be written: {exc.strerror}") from None
        lock.release()
        try:
            with fh:
                try:
                    proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, env=_clean_env(),
                                            start_new_session=True,
                                            preexec_fn=_die_with_parent
                                            if sys.platform.startswith("linux") else None)
                except OSError as exc:
                    raise GridiscError(f"the launcher {cmd[0]} cannot start: "
                                       f"{exc.strerror}") from None
                sent, killed = _wait(proc, stop)
        finally:
            lock.__enter__()
    rc = proc.returncode
    try:
        with open(log_path) as f:
            f.seek(start)
            text = f.read()
    except OSError:
        text = ""
    if rc == 0:
        try:
            summary = json.loads((out / "summary.json").read_text())
        except (OSError, ValueError):
            raise GridiscError(f"the launched run exited 0 without a summary.json (its "
                               f"output: {log_path})") from None
        if summary.get("gridisc_version") != version:
            raise GridiscError(f"the launched run ran gridisc {summary.get('gridisc_version')}, "
                               f"the campaign {version}: the launcher's python must run the "
                               f"same code")
        if summary.get("ranks") != launch.ranks:
            raise GridiscError(f"the launched run ran on {summary.get('ranks')} rank(s), not "
                               f"{launch.ranks}: the launcher {cmd[0]} did not start one MPI "
                               f"job of {launch.ranks}")
        return summary
    if killed:
        raise KeyboardInterrupt(f"stopped by {stop.signal}: its launcher was still running "
                                f"{KILL_AFTER_S:g} s after its SIGTERM and was killed "
                                f"(SIGKILL); a resume continues from its last complete "
                                f"checkpoint (its output: {log_path})")
    if rc == 130:
        raise KeyboardInterrupt(_said(text, "interrupted: ") or "stopped")
    line = _said(text, "error: ")
    if sent and line is None:
        # the SIGTERM came before the ranks had their handlers (imports, build, cache load):
        # the launcher ended by it, with no error of the run's own; a stop, as a serial
        # run's at that moment (before 2026-12-25 a failed row)
        raise KeyboardInterrupt(f"stopped by {stop.signal} while it started (the launcher "
                                f"exited with status {rc}; its output: {log_path})")
    if rc < 0:
        why = f"the launcher was killed by {signal.Signals(-rc).name}"
    else:
        why = f"the launcher exited with status {rc}"
    if line is None:
        raise GridiscError(f"{why} (its output: {log_path})")
    if rc == 2 and "is being written by" in line:   # the type the process boundary lost
        from gridisc.io.lock import DirectoryInUse
        raise DirectoryInUse(line)
    raise _STATUS.get(rc, GridiscError)(line)
