"""The `powderdem` command for the CLI tests: ``$POWDERDEM``, a temporary directory per test for
scene files and outputs, and a runner that checks the exit status."""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import unittest
from pathlib import Path
from typing import Optional


def binary() -> str:
    path = os.environ.get("POWDERDEM")
    if not path:
        raise unittest.SkipTest("POWDERDEM (the powderdem binary) is not set")
    return path


class CliTestCase(unittest.TestCase):
    """``self.dir``: a fresh temporary directory; ``powderdem(...)`` runs the command there."""

    directory_prefix = "powderdem-cli-"

    def setUp(self) -> None:
        temporary = tempfile.TemporaryDirectory(prefix=self.directory_prefix)
        self.addCleanup(temporary.cleanup)
        self.dir = Path(temporary.name)

    def powderdem(self, *args: str, status: int = 0, timeout: float = 120.0,
                  environment: Optional[dict[str, str]] = None) -> subprocess.CompletedProcess:
        result = subprocess.run([binary(), *args], capture_output=True, text=True,
                                timeout=timeout, env={**os.environ, **(environment or {})})
        self.assertEqual(result.returncode, status, f"powderdem {' '.join(args)}:\n{result.stderr}")
        return result

    def scene_file(self, scene: dict) -> str:
        path = self.dir / f"{scene['name']}-{len(list(self.dir.iterdir()))}.json"
        path.write_text(json.dumps(scene))
        return str(path)
