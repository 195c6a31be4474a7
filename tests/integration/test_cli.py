"""powderdem-client against a live server: each command as a user would type it, checking the
printed results and the exit codes, including the error path (server message and field path)."""

import json
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

import small_scenes
from server_fixture import REPO_ROOT, ServerTestCase

SCRIPT = REPO_ROOT / "clients" / "python" / "powderdem-client"


class CliTest(ServerTestCase):
    server_options = {"allow_shutdown": True}

    def setUp(self):
        super().setUp()
        scene_dir = tempfile.TemporaryDirectory(prefix="powderdem-cli-")
        self.addCleanup(scene_dir.cleanup)
        self.scene_file = Path(scene_dir.name) / "blade.json"
        self.scene_file.write_text(json.dumps(small_scenes.blade()))
        self.settle_file = Path(scene_dir.name) / "settle.json"
        self.settle_file.write_text(json.dumps(small_scenes.settle()))

    def cli(self, *args, expect=0, via_script=False):
        command = [str(SCRIPT)] if via_script else [sys.executable, "-m", "powderdem.cli"]
        done = subprocess.run(
            [*command, "--connection", str(self.server.connection_file), *args],
            capture_output=True,
            text=True,
            timeout=60,
        )
        self.assertEqual(
            done.returncode,
            expect,
            f"powderdem-client {' '.join(args)}\n{done.stdout}\n{done.stderr}",
        )
        return done

    def test_status_create_step_query_set_get(self):
        status = self.cli("status", via_script=True).stdout
        self.assertIn("protocol 1.", status)
        self.assertIn("runs      0", status)

        created = self.cli(
            "create", str(self.scene_file), "--set", "end_time_s=0.02", "--run-id", "cli-run"
        ).stdout
        self.assertIn("cli-run", created)
        self.assertIn("IDLE", created)
        self.assertIn("cli-run", self.cli("status").stdout)

        stepped = self.cli("step", "cli-run", "--steps", "200")
        self.assertIn("step 200", stepped.stdout)
        self.assertIn("cli-run", stepped.stderr, "progress goes to stderr")

        result = json.loads(
            self.cli("query", "cli-run", "--fields", "position,temperature", "--json").stdout
        )
        count = result["particles"]["count"]
        self.assertGreater(count, 50)
        self.assertEqual(len(result["particles"]["position"]), count)
        self.assertEqual(len(result["particles"]["position"][0]), 3)
        self.assertEqual(result["run"]["step"], 200)
        self.assertEqual(result["diagnostics"]["step"], 200)

        region = "0,0,0,1e-4,1,1"
        inside = json.loads(
            self.cli(
                "query", "cli-run", "--fields", "position", "--region", region, "--json"
            ).stdout
        )
        self.assertLess(inside["particles"]["count"], count)
        self.assertTrue(all(p[0] <= 1e-4 for p in inside["particles"]["position"]))
        table = self.cli("query", "cli-run", "--grid", "4,2").stdout
        self.assertIn("mean_temperature_k", table)
        self.assertIn("kinetic_energy_j", table)

        self.assertIn(
            "applied at",
            self.cli("set", "cli-run", "blade.speed_m_per_s=0.2", "blade.gap_m=6e-6").stdout,
        )
        got = self.cli("get", "cli-run", "blade.speed_m_per_s", "blade.gap_m").stdout
        self.assertIn("blade.speed_m_per_s = 0.2", got)
        self.assertIn("blade.gap_m = 6e-06", got)
        scene = json.loads(self.cli("get", "cli-run").stdout)
        self.assertEqual(scene["blade"]["speed_m_per_s"], 0.2)

    def test_errors_print_status_message_and_field(self):
        self.cli("create", str(self.scene_file), "--run-id", "r")
        bad = self.cli("set", "r", "materials[0].poisson_ratio=0.9", expect=1)
        self.assertIn("INVALID_ARGUMENT", bad.stderr)
        self.assertIn("field: ", bad.stderr)
        self.assertIn("poisson_ratio", bad.stderr)
        missing = self.cli("step", "nope", "--steps", "1", expect=1)
        self.assertIn("NOT_FOUND", missing.stderr)
        self.assertIn("error:", self.cli("create", "no-such-bundled-scene", expect=1).stderr)
        self.assertIn("error:", self.cli("query", "r", "--fields", "bogus", expect=2).stderr)

    def test_step_no_wait_pause_checkpoint_restore_delete(self):
        self.cli("create", str(self.settle_file), "--run-id", "long")
        stepping = self.cli("step", "long", "--steps", "100000000", "--no-wait").stdout
        self.assertIn("STEPPING", stepping)
        self.assertRegex(stepping, r"threads [1-9]", "a stepping run shows its thread count")
        self.assertIn("PAUSED", self.cli("pause", "long").stdout)
        path = self.cli("checkpoint", "long", "cp1").stdout.split()[0]
        self.assertIn("cp1", path)
        restored = self.cli("restore", path, "--run-id", "again").stdout
        self.assertIn("again", restored)
        by_name = self.cli("restore", "--from-run", "long", "--checkpoint", "cp1", "--run-id", "more")
        self.assertIn("more", by_name.stdout)
        self.cli("delete", "more")
        self.assertIn("deleted long", self.cli("delete", "long").stdout)
        self.assertRegex(self.cli("status").stdout, r"long +STOPPED", "its files stay, listed")

    def test_step_deadline_and_until_time(self):
        self.cli("create", str(self.settle_file), "--run-id", "t")
        self.cli("step", "t", "--until-time", "1e-5")
        run = json.loads(self.cli("query", "t", "--json").stdout)["run"]
        self.assertLessEqual(
            abs(run["time_s"] - 1e-5), run["dt_s"] / 2, "not the step nearest the target"
        )
        timed_out = self.cli("step", "t", "--steps", "100000000", "--deadline", "0.5", expect=3)
        self.assertIn("still stepping", timed_out.stderr)
        self.cli("pause", "t")

    def test_watch_prints_frames(self):
        self.cli("create", str(self.settle_file), "--run-id", "w", "--diagnostics-interval", "1e-6")
        watcher = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "powderdem.cli",
                "--connection",
                str(self.server.connection_file),
                "watch",
                "w",
                "--topics",
                "diagnostics",
                "--count",
                "3",
                "--timeout",
                "30",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.addCleanup(watcher.kill)
        self.cli("step", "w", "--steps", "100000000", "--no-wait")
        out, err = watcher.communicate(timeout=60)
        self.assertEqual(watcher.returncode, 0, err)
        lines = out.strip().splitlines()
        self.assertEqual(len(lines), 3)
        self.assertTrue(all(line.startswith("diagnostics") for line in lines), out)
        self.cli("pause", "w")

    def test_shutdown(self):
        self.server.exit_expected = True
        self.assertIn("shutting down", self.cli("shutdown").stdout)
        self.assertEqual(self.server.wait_exit(timeout_s=15), 0)


if __name__ == "__main__":
    unittest.main()
