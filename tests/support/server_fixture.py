"""Start a real powderdemd for a test, and always stop it.

Each server gets loopback ephemeral ports (``tcp://127.0.0.1:*``) and a fresh temporary data
directory, and is ready once it has written ``connection.json`` there. Stopping is terminate,
then kill after a timeout; ``atexit`` and the parent-death signal make sure no server outlives
the test process, even one killed by a ctest timeout.

The binary is ``$POWDERDEMD``, else the newest ``<repo>/build*/server/powderdemd``; tests are
skipped (not failed) only when neither exists, as when running them by hand before a build.
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import subprocess
import tempfile
import time
import unittest
import weakref
from pathlib import Path
from typing import Optional, Sequence

import powderdem

LOOPBACK_ANY_PORT = "tcp://127.0.0.1:*"
REPO_ROOT = Path(__file__).resolve().parents[2]
_LIVE: "weakref.WeakSet[ServerProcess]" = weakref.WeakSet()


def find_binary() -> str:
    """The powderdemd to test; raises unittest.SkipTest when there is none at all."""
    configured = os.environ.get("POWDERDEMD")
    if configured:
        if not os.access(configured, os.X_OK):
            raise FileNotFoundError(f"POWDERDEMD={configured} is not an executable")
        return configured
    built = [p for p in REPO_ROOT.glob("build*/server/powderdemd") if os.access(p, os.X_OK)]
    if not built:
        raise unittest.SkipTest(
            "no powderdemd: build it (ninja -C build powderdemd) or set POWDERDEMD"
        )
    return str(max(built, key=lambda p: p.stat().st_mtime))


def _die_with_parent() -> list[str]:
    """A command prefix that has the server get SIGTERM when the test process dies, however it
    dies (util-linux setpriv sets the parent-death signal, then execs the server). Unlike a
    preexec_fn this is safe with threads (ZeroMQ's) running in the test process."""
    setpriv = shutil.which("setpriv")
    return [setpriv, "--pdeathsig", "TERM", "--"] if setpriv else []


def poll_until(condition, timeout_s: float, interval_s: float = 0.02, what: str = "condition"):
    """Call ``condition`` until it returns something truthy, and return that; AssertionError
    after ``timeout_s``. The tests' replacement for sleeping a guessed time."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")
        time.sleep(interval_s)


class ServerProcess:
    """One powderdemd child process with its own data directory."""

    def __init__(
        self,
        *extra_args: str,
        allow_shutdown: bool = False,
        max_runs: Optional[int] = None,
        max_particles: Optional[int] = None,
        max_message_bytes: Optional[int] = None,
        curve_secret_key: Optional[Path] = None,
        curve_public_key: Optional[Path] = None,
        curve_allowed_clients: Optional[Path] = None,
        bind: str = LOOPBACK_ANY_PORT,
        pub: str = LOOPBACK_ANY_PORT,
        binary: Optional[str] = None,
    ) -> None:
        self.binary = binary or find_binary()
        self.root = Path(tempfile.mkdtemp(prefix="powderdemd-test-"))
        self.data_dir = self.root / "data"
        self.data_dir.mkdir()
        self.log_path = self.root / "powderdemd.log"
        self.connection_file = self.data_dir / "connection.json"
        self.exit_expected = False
        self.process: Optional[subprocess.Popen] = None
        self.info: Optional[powderdem.ConnectionInfo] = None
        self._saved_log = ""  # the log's tail, kept when the directory is removed
        options = {
            "--max-runs": max_runs,
            "--max-particles": max_particles,
            "--max-message-bytes": max_message_bytes,
            "--curve-secret-key": curve_secret_key,
            "--curve-public-key": curve_public_key,
            "--curve-allowed-clients": curve_allowed_clients,
            "--scene-dir": os.environ.get("POWDERDEM_SCENE_DIR") or None,
        }
        self.args = [self.binary, "--bind", bind, "--pub", pub, "--data-dir", str(self.data_dir)]
        for flag, value in options.items():
            if value is not None:
                self.args += [flag, str(value)]
        if allow_shutdown:
            self.args.append("--allow-shutdown")
        self.args += list(extra_args)

    def start(self, timeout_s: float = 20.0) -> "ServerProcess":
        """Launch and wait until connection.json names this process."""
        with open(self.log_path, "wb") as log:
            self.process = subprocess.Popen(
                _die_with_parent() + self.args,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        _LIVE.add(self)
        try:
            self.info = poll_until(self._ready, timeout_s, what=f"{self.connection_file}")
        except BaseException:
            self.stop()
            raise
        return self

    def _ready(self) -> Optional[powderdem.ConnectionInfo]:
        if self.process.poll() is not None:
            raise RuntimeError(
                f"powderdemd exited with {self.process.returncode} before it was ready:\n"
                f"{self.log_tail()}"
            )
        try:
            data = json.loads(self.connection_file.read_text())
        except (OSError, ValueError):  # not written yet, or half written
            return None
        if int(data.get("pid", self.process.pid)) != self.process.pid:
            return None
        return powderdem.ConnectionInfo.load(self.connection_file)

    @property
    def running(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def client(self, **options) -> powderdem.Client:
        return powderdem.Client(connection_file=self.connection_file, **options)

    def wait_exit(self, timeout_s: float) -> int:
        """Wait for the server to exit by itself; its exit status."""
        return self.process.wait(timeout=timeout_s)

    def stop(self, timeout_s: float = 10.0) -> Optional[int]:
        """Terminate (SIGTERM), kill if it lingers; returns the exit status. Idempotent."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        _LIVE.discard(self)
        if self.root.exists() and not os.environ.get("POWDERDEM_KEEP_TEST_DATA"):
            self._saved_log = self.log_tail(200)
            shutil.rmtree(self.root, ignore_errors=True)
        return None if self.process is None else self.process.returncode

    def log_tail(self, lines: int = 40) -> str:
        if not self.log_path.exists():
            return "\n".join(self._saved_log.splitlines()[-lines:])
        return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])


@atexit.register
def _stop_all() -> None:
    for server in list(_LIVE):
        server.stop(timeout_s=2.0)


class ServerTestCase(unittest.TestCase):
    """A test case whose every test gets its own server (``self.server``) and client.

    Set ``server_options`` (ServerProcess keyword arguments) on the class. After each test the
    server must still be running unless the test called ``self.server.exit_expected = True``:
    a server that died on its own fails the test, with its log.
    """

    server_options: dict = {}
    server_args: Sequence[str] = ()
    client_timeout_s = 10.0

    def setUp(self) -> None:
        self.server = ServerProcess(*self.server_args, **self.server_options)
        self.addCleanup(self._stop_server)
        self.server.start()
        self.client = self.server.client(timeout_s=self.client_timeout_s)
        self.addCleanup(self.client.close)

    def _stop_server(self) -> None:
        died = (
            self.server.info is not None
            and not self.server.running
            and not self.server.exit_expected
        )
        status = self.server.process.returncode if self.server.process else None
        log = self.server.log_tail()
        self.server.stop()
        if died:
            self.fail(f"powderdemd exited on its own with status {status}; log:\n{log}")
