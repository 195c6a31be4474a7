"""Start a powderdemd on this machine, and always stop it.

The server binds loopback ephemeral ports (``tcp://127.0.0.1:*``) unless told otherwise and is
ready once it has written ``connection.json`` into its data directory. Stopping is SIGTERM, then
SIGKILL after a timeout; ``atexit`` stops servers left running when Python exits, and where
util-linux ``setpriv`` is on PATH the server also gets SIGTERM when the Python *thread* that
started it ends, however it ends (so start servers from a thread that lives as long as they should).

    with LocalServer("build/server/powderdemd", "out/data") as server:
        client = server.client()
"""

from __future__ import annotations

import atexit
import shutil
import subprocess
import time
import weakref
from pathlib import Path
from typing import Callable, Optional, TypeVar

from powderdem.client import Client
from powderdem.connection import ConnectionInfo, PathLike
from powderdem.errors import TimeoutError

LOOPBACK_ANY_PORT = "tcp://127.0.0.1:*"
T = TypeVar("T")
_LIVE: "weakref.WeakSet[LocalServer]" = weakref.WeakSet()


def poll_until(condition: Callable[[], T], timeout_s: float, interval_s: float = 0.02,
               what: str = "condition") -> T:
    """Call ``condition`` until it returns something truthy, and return that; AssertionError
    after ``timeout_s``. The replacement for sleeping a guessed time."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")
        time.sleep(interval_s)


def _die_with_parent() -> list[str]:
    """A command prefix that has the server get SIGTERM when this process dies, however it dies
    (util-linux setpriv sets the parent-death signal, then execs the server). Unlike a
    preexec_fn this is safe with threads (ZeroMQ's) running in this process."""
    setpriv = shutil.which("setpriv")
    return [setpriv, "--pdeathsig", "TERM", "--"] if setpriv else []


class LocalServer:
    """One powderdemd child process writing into ``data_dir`` (created if missing), its log in
    ``data_dir/powderdemd.log``. Options mirror the server's flags (``--max-runs`` is
    ``max_runs=``); ``extra_args`` are passed on as they are."""

    def __init__(
        self,
        binary: PathLike,
        data_dir: PathLike,
        *extra_args: str,
        allow_shutdown: bool = False,
        max_runs: Optional[int] = None,
        max_particles: Optional[int] = None,
        max_message_bytes: Optional[int] = None,
        curve_secret_key: Optional[PathLike] = None,
        curve_public_key: Optional[PathLike] = None,
        curve_allowed_clients: Optional[PathLike] = None,
        scene_dir: Optional[PathLike] = None,
        threads: Optional[int] = None,
        bind: str = LOOPBACK_ANY_PORT,
        pub: str = LOOPBACK_ANY_PORT,
    ) -> None:
        self.binary = str(binary)
        self.data_dir = Path(data_dir)
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = self.data_dir / "powderdemd.log"
        self.connection_file = self.data_dir / "connection.json"
        self.process: Optional[subprocess.Popen] = None
        self.info: Optional[ConnectionInfo] = None
        options = {
            "--max-runs": max_runs,
            "--max-particles": max_particles,
            "--max-message-bytes": max_message_bytes,
            "--curve-secret-key": curve_secret_key,
            "--curve-public-key": curve_public_key,
            "--curve-allowed-clients": curve_allowed_clients,
            "--scene-dir": scene_dir,
            "--threads": threads,
        }
        self.args = [self.binary, "--bind", bind, "--pub", pub, "--data-dir", str(self.data_dir)]
        for flag, value in options.items():
            if value is not None:
                self.args += [flag, str(value)]
        if allow_shutdown:
            self.args.append("--allow-shutdown")
        self.args += list(extra_args)

    def __enter__(self) -> "LocalServer":
        return self.start()

    def __exit__(self, *exc_info: object) -> None:
        self.stop()

    def start(self, timeout_s: float = 20.0) -> "LocalServer":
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
        except AssertionError as timeout:
            self.stop()
            raise TimeoutError(f"powderdemd did not start: {timeout}\n{self.log_tail()}") from None
        except BaseException:
            self.stop()
            raise
        return self

    def _ready(self) -> Optional[ConnectionInfo]:
        if self.process.poll() is not None:
            raise RuntimeError(
                f"powderdemd exited with {self.process.returncode} before it was ready:\n"
                f"{self.log_tail()}"
            )
        try:
            info = ConnectionInfo.load(self.connection_file)
        except (OSError, ValueError):  # not written yet, or half written
            return None
        return info if info.pid in (0, self.process.pid) else None

    @property
    def running(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def client(self, **options) -> Client:
        return Client(connection_file=self.connection_file, **options)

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
        return None if self.process is None else self.process.returncode

    def log_tail(self, lines: int = 40) -> str:
        if not self.log_path.exists():
            return ""
        return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])


@atexit.register
def _stop_all() -> None:
    for server in list(_LIVE):
        server.stop(timeout_s=2.0)
