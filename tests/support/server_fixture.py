"""Start a real powderdemd for a test, and always stop it.

Each server gets loopback ephemeral ports (``tcp://127.0.0.1:*``) and a fresh temporary data
directory (powderdem.local_server does the starting and stopping; this adds the temporary
directory and the unittest plumbing).

The binary is ``$POWDERDEMD``, else the newest ``<repo>/build*/server/powderdemd``; tests are
skipped (not failed) only when neither exists, as when running them by hand before a build.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import unittest
from pathlib import Path
from typing import Optional, Sequence

from powderdem.local_server import LocalServer, poll_until  # noqa: F401 (poll_until: for the tests)

REPO_ROOT = Path(__file__).resolve().parents[2]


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


class ServerProcess(LocalServer):
    """A LocalServer in a fresh temporary directory, removed (with the log kept in memory) when
    the server stops, unless POWDERDEM_KEEP_TEST_DATA is set."""

    def __init__(self, *extra_args: str, binary: Optional[str] = None, **options) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="powderdemd-test-"))
        options.setdefault("scene_dir", os.environ.get("POWDERDEM_SCENE_DIR") or None)
        super().__init__(binary or find_binary(), self.root / "data", *extra_args, **options)
        self.exit_expected = False
        self._saved_log = ""

    def stop(self, timeout_s: float = 10.0) -> Optional[int]:
        status = super().stop(timeout_s)
        if self.root.exists() and not os.environ.get("POWDERDEM_KEEP_TEST_DATA"):
            self._saved_log = super().log_tail(200)
            shutil.rmtree(self.root, ignore_errors=True)
        return status

    def log_tail(self, lines: int = 40) -> str:
        if self.log_path.exists():
            return super().log_tail(lines)
        return "\n".join(self._saved_log.splitlines()[-lines:])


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
