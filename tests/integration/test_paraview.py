"""docs/output.md's ParaView recipe as a user follows it, run by pvpython (Debian's paraview) on
a run file that `powderdem run` writes: every body drawn as a sphere of its own radius, both as
Point Gaussian and as Glyph, rendered to PNG files. Skipped only when pvpython is not installed."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import unittest
from pathlib import Path

import small_scenes

HERE = Path(__file__).resolve().parent


class ParaViewRecipeTest(unittest.TestCase):
    def virtual_display(self) -> str:
        """Debian's ParaView renders through GLX: without a display, on an Xvfb of its own, on a
        display number Xvfb picks itself (-displayfd), so parallel tests do not collide."""
        if shutil.which("Xvfb") is None:
            self.skipTest("no DISPLAY and no Xvfb (Debian: apt-get install xvfb)")
        read_end, write_end = os.pipe()
        server = subprocess.Popen(
            ["Xvfb", "-displayfd", str(write_end), "-nolisten", "tcp", "-ac", "-screen", "0",
             "1024x768x24"],
            pass_fds=(write_end,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        os.close(write_end)
        self.addCleanup(server.wait, 10)
        self.addCleanup(server.terminate)
        with os.fdopen(read_end) as announced:
            number = announced.readline().strip()
        self.assertTrue(number, "Xvfb did not start")
        return f":{number}"

    def test_recipe_draws_every_body_at_its_radius(self):
        pvpython = shutil.which("pvpython")
        if pvpython is None:
            self.skipTest("pvpython is not installed (Debian: apt-get install paraview)")
        powderdem = os.environ.get("POWDERDEM")
        if not powderdem:
            self.skipTest("POWDERDEM (the powderdem binary) is not set")
        with tempfile.TemporaryDirectory(prefix="powderdem-paraview-") as directory:
            out = Path(directory)
            scene = small_scenes.settle((4, 3, 2), end_time_s=2e-4)
            (out / "scene.json").write_text(json.dumps(scene))
            subprocess.run([powderdem, "run", str(out / "scene.json"), "--out",
                            str(out / "run.h5"), "--quiet"], check=True, timeout=120)
            command = [pvpython, "--force-offscreen-rendering", str(HERE / "paraview_recipe.py"),
                       str(out / "run.xdmf"), str(out), str(4 * 3 * 2),
                       repr(small_scenes.DIAMETER_M / 2)]
            environment = dict(os.environ)
            if not environment.get("DISPLAY"):
                environment["DISPLAY"] = self.virtual_display()
            shown = subprocess.run(command, capture_output=True, text=True, timeout=300,
                                   env=environment)
            if "bad X server connection" in shown.stderr + shown.stdout:
                # A fresh Xvfb now and then refuses the first connection on a busy machine.
                shown = subprocess.run(command, capture_output=True, text=True, timeout=300,
                                       env=environment)
            self.assertEqual(shown.returncode, 0, shown.stdout + shown.stderr)
            for name in ("point_gaussian.png", "glyph.png"):
                image = out / name
                self.assertTrue(image.is_file(), name)
                self.assertEqual(image.read_bytes()[:8], b"\x89PNG\r\n\x1a\n", name)


if __name__ == "__main__":
    unittest.main()
