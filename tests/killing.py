"""hybrid's command line run, and killed with SIGKILL at a chosen moment: the one home of the fault tests' kills.

A small run of the installed script spends three of its four seconds
importing, which writes nothing, so kills at moments spread over its
duration would mostly hit the imports, and each kill and rerun would pay
them again. :class:`Hybrid` imports hybrid once, in a server process that
forks one child per command line. The child is the command as the script
runs it (:func:`hybrid.cli.main` with the arguments, in the working folder,
with the environment asked for, stdout and stderr to files); the server
kills it at the moment asked for, timed from the fork, and reports how it
ended. Each kill so lands in hybrid's own work: loading, analysing, writing,
swapping. The GL context and Embree are made in each child, never in the
server: neither survives a fork.

Used by ``tests/test_faults.py``; run as a script it is the server.
"""

import json
import os
import random
import select
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Run:
    """How one command line ended: its exit status (``-9`` when killed), whether SIGKILL ended it, its seconds, its stdout and stderr."""

    status: int
    killed: bool
    seconds: float
    stdout: str
    stderr: str


class Hybrid:
    """A server that runs hybrid's command lines one at a time, each in a forked child (see the module docstring)."""

    def __init__(self):
        self.server = subprocess.Popen([sys.executable, __file__], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def run(self, arguments, cwd, *, kill_after=None, env=None):
        """``hybrid ARGUMENTS`` in ``cwd`` with ``env`` over this environment, killed ``kill_after`` seconds after it started if still running."""
        import tempfile

        with tempfile.TemporaryDirectory(prefix="hybrid-run-") as logs:  # this process's temp folder, not the child's TMPDIR
            request = {"arguments": [str(a) for a in arguments], "cwd": str(cwd), "env": env or {}, "kill_after": kill_after, "logs": logs}
            self.server.stdin.write(json.dumps(request) + "\n")
            self.server.stdin.flush()
            reply = json.loads(self.server.stdout.readline())
            stdout, stderr = (Path(logs, name).read_text(errors="replace") for name in ("stdout", "stderr"))
        return Run(reply["status"], reply["killed"], reply["seconds"], stdout, stderr)

    def kill(self, arguments, cwd, share, length, *, env=None, tries=10):
        """Run ``arguments`` and kill it at ``share`` of its ``length`` (seconds); the run that was killed.

        A run quicker than ``length`` may end first (it then wrote its whole
        result): the kill is tried again at the same share of the quickest
        run's length, a little less each try (a loaded machine's runs vary),
        so the moments keep their spread over the run.
        """
        for _ in range(tries):
            done = self.run(arguments, cwd, kill_after=share * length, env=env)
            if done.killed:
                return done
            length = 0.95 * min(length, done.seconds)
        raise AssertionError(f"hybrid {' '.join(map(str, arguments))}: ended before {share:.0%} of its length in {tries} tries")

    def close(self):
        self.server.stdin.close()
        self.server.wait(timeout=30)


def shares(count, seed):
    """``count`` seeded moments of a run as shares of its length, spread over it: one at a random point of each of ``count`` equal slices."""
    rng = random.Random(seed)
    return [(slot + rng.random()) / count for slot in range(count)]


def _serve():
    """Read one JSON request a line, run it in a forked child, answer with how it ended."""
    _preload()
    for line in sys.stdin:
        request = json.loads(line)
        started = time.monotonic()
        child = os.fork()
        if child == 0:
            _child(request)
        status, killed = _wait(child, request["kill_after"])
        print(json.dumps({"status": status, "killed": killed, "seconds": time.monotonic() - started}), flush=True)


def _preload():
    """Import every module of hybrid and every module its code imports anywhere, at the top or inside a function.

    What a command imports inside a function is imported while it runs: a
    second of every small run, and each child would pay it again. Dask's
    ``distributed`` (sweep workers only) is left out: it starts threads of
    its own, which a fork does not carry.
    """
    import ast
    import importlib
    import pkgutil

    import hybrid
    import reference

    for package in (hybrid, reference):
        for module in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            source = importlib.import_module(module.name).__file__
            for node in ast.walk(ast.parse(Path(source).read_text())):
                outside = [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 else []
                outside += [alias.name for alias in node.names] if isinstance(node, ast.Import) else []
                for name in outside:
                    if name.split(".")[0] != "distributed":
                        importlib.import_module(name)


def _wait(child, kill_after):
    """Wait for ``child``, killing it after ``kill_after`` seconds (None: never); (exit status, killed by SIGKILL)."""
    handle = os.pidfd_open(child)  # names this process even after it ends: no signal to a reused pid
    try:
        if not select.select([handle], [], [], kill_after)[0]:
            signal.pidfd_send_signal(handle, signal.SIGKILL)
    finally:
        os.close(handle)
    _, status = os.waitpid(child, 0)
    return os.waitstatus_to_exitcode(status), os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL


def _child(request):
    """Be the command line of ``request``: the installed script's ``main`` in its folder and environment; never returns."""
    import tempfile
    import traceback

    from hybrid.cli import main

    os.chdir(request["cwd"])
    os.environ.update(request["env"])
    tempfile.tempdir = None  # gettempdir() reads TMPDIR again
    os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
    for descriptor, name in ((1, "stdout"), (2, "stderr")):
        os.dup2(os.open(os.path.join(request["logs"], name), os.O_WRONLY | os.O_CREAT, 0o644), descriptor)
    sys.argv = ["hybrid", *request["arguments"]]
    try:
        main()
        code = 0
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else (0 if done.code is None else 1)
    except BaseException:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    _serve()
