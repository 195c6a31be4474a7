"""The engine's bounds as a user meets them through `powderdem` (engine/cli), one test per class:
every refusal names the field, states the limit and exits 2 at once; what a flag forces is logged;
what goes wrong while running stops the run (exit 3) instead of hanging or hiding it.

No server here: these drive the binary named by $POWDERDEM, each under a timeout far below what
the unbounded cases used to cost.
"""

from __future__ import annotations

import json
import subprocess
import unittest

import h5py

import small_scenes
from cli_fixture import CliTestCase, binary


def memory_available_bytes() -> float:
    with open("/proc/meminfo", encoding="ascii") as meminfo:
        for line in meminfo:
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024.0
    return float("inf")


def head_on(gap_steps: float = 3.5) -> dict:
    """Two PA12 spheres approaching each other head-on at 0.1 m/s between two walls, undamped, no
    gravity: nothing feeds energy in, and they collide again and again."""
    radius = small_scenes.DIAMETER_M / 2
    width = 40 * small_scenes.DIAMETER_M
    return {
        "name": "head-on",
        "domain": {"box": {"upper_m": {"x": width, "y": width, "z": width}}, "periodic_y": False},
        "materials": [{"name": "pa12", "normal_dissipation_s": 0.0, "surface_energy_j_per_m2": 0.0}],
        "walls": [{"name": "left", "point_m": {"x": 0.3 * width}, "normal": {"x": 1}},
                  {"name": "right", "point_m": {"x": 0.7 * width}, "normal": {"x": -1}}],
        "models": {"tangential": "TANGENTIAL_MODEL_NONE", "thermal_softening": False},
        "populations": [{"name": "pa12", "diameter_min_m": 2 * radius, "diameter_max_m": 2 * radius}],
        "insertions": [{"explicit_list": {"particles": [
            {"position_m": {"x": 0.45 * width, "y": 0.5 * width, "z": 0.5 * width},
             "velocity_m_per_s": {"x": 0.05}, "radius_m": radius},
            {"position_m": {"x": 0.55 * width, "y": 0.5 * width, "z": 0.5 * width},
             "velocity_m_per_s": {"x": -0.05}, "radius_m": radius}]}}],
        "gravity_m_per_s2": {"z": 0.0},
        "guards": {"check_interval_steps": 10},
        "end_time_s": 0.02,
        "output": {"snapshot_interval_s": 0.01, "series_interval_s": 0.001},
    }


class CliBoundsTest(CliTestCase):
    directory_prefix = "powderdem-bounds-"



    def refused(self, scene: dict, *sets: str, path: str, limit: str, command: str = "validate"
                ) -> str:
        args = [command, self.scene_file(scene)]
        if command == "run":
            args += ["--out", str(self.dir / "refused.h5")]
        for assignment in sets:
            args += ["--set", assignment]
        err = self.powderdem(*args, status=2).stderr
        self.assertIn(f"invalid scene: {path}:", err)
        self.assertIn(limit, err)
        self.assertFalse((self.dir / "refused.h5").exists(), "nothing starts on a refused scene")
        return err

    def test_intervals_and_counts_that_drive_loops_are_bounded(self) -> None:
        scene = small_scenes.settle()
        self.refused(scene, "output.series_interval_s=1e-300", path="output.series_interval_s",
                     limit="the time step", command="run")
        self.refused(scene, "output.snapshot_interval_s=1e-300",
                     path="output.snapshot_interval_s", limit="the time step")
        self.refused(scene, "end_time_s=1e300", path="end_time_s", limit="(2^53)", command="run")
        self.refused(scene, "guards.check_interval_steps=1e12",
                     path="guards.check_interval_steps", limit="1000000]")
        scene = small_scenes.settle()
        scene["insertions"] = [{"random_box": {
            "region": scene["insertions"][0]["lattice"]["region"], "target_volume_m3": 1.0,
            "max_attempts": "1000000000000"}}]
        self.refused(scene, path="insertions[0].random_box.max_attempts", limit="100000000]",
                     command="run")

    def test_a_restitution_target_out_of_reach_is_refused_at_once(self) -> None:
        scene = small_scenes.settle()
        scene["materials"] = [{"name": "pa12", "restitution": {
            "coefficient": 1e-9, "impact_speed_m_per_s": 0.05}}]
        self.refused(scene, path="materials[0].restitution.coefficient", limit="[0.000308")
        # A hundred materials at reachable targets near the edge cost a few seconds, not minutes.
        scene["materials"] = [{"name": f"m{i}", "restitution": {
            "coefficient": 3.1e-4 * (1 + 0.01 * i), "impact_speed_m_per_s": 0.05}}
            for i in range(100)]
        scene["populations"][0]["material"] = "m0"
        out = self.powderdem("validate", self.scene_file(scene), status=0).stdout
        self.assertEqual(out.count("solved for restitution"), 100)

    def test_memory_is_estimated_from_the_particles_and_refused_beyond_the_machine(self) -> None:
        # A few hundred bytes of scene: a kilometre-wide box with 192 spheres. The estimate (and
        # the grids) follow the particles, not the box.
        scene = small_scenes.settle()
        scene["domain"]["box"]["upper_m"] = {"x": 1000.0, "y": 1000.0, "z": 1000.0}
        scene["domain"]["periodic_y"] = False
        self.assertLess(len(json.dumps(scene)), 1200)
        out = self.powderdem("validate", self.scene_file(scene), status=0).stdout
        memory_mib = float(out.split("memory           ~")[1].split()[0])
        self.assertLess(memory_mib, 200.0)
        # 9e7 spheres: about 200 GB, more than this machine has.
        if memory_available_bytes() > 1e12:
            self.skipTest("this machine has more than 1 TB available")
        scene = small_scenes.settle()
        scene["domain"]["box"]["upper_m"] = {"x": 0.02, "y": 0.02, "z": 0.01}
        scene["insertions"] = [{"random_box": {
            "region": {"upper_m": {"x": 0.02, "y": 0.02, "z": 0.01}},
            "target_volume_m3": 9e7 * 1.41e-14}}]
        err = self.refused(scene, path="scene", limit="MemAvailable", command="run")
        self.assertIn("memory estimate of", err)

    def test_finite_but_absurd_values_are_refused_with_the_field(self) -> None:
        scene = small_scenes.settle()
        for assignment, path in (
                ("materials[0].density_kg_per_m3=1e300", "materials[0].density_kg_per_m3"),
                ("materials[0].youngs_modulus_pa=1e-300", "materials[0].youngs_modulus_pa"),
                ("populations[0].diameter_min_m=1e-300", "populations[0].diameter_min_m"),
                ("populations[0].diameter_max_m=1e300", "populations[0].diameter_max_m"),
                ("end_time_s=1e300", "end_time_s")):
            with self.subTest(assignment):
                self.refused(scene, assignment, path=path, limit="", command="run")

    def test_a_population_error_names_the_population(self) -> None:
        scene = small_scenes.settle()
        scene["materials"] = [{"name": "pa12", "restitution": {
            "coefficient": 0.7, "impact_speed_m_per_s": 0.05}}]
        scene["populations"][0]["diameter_min_m"] = -30e-6
        self.refused(scene, path="populations[0].diameter_min_m", limit="got -3e-05")

    def test_overlapping_explicit_particles_are_refused_naming_both(self) -> None:
        scene = head_on()
        particles = scene["insertions"][0]["explicit_list"]["particles"]
        particles[1]["position_m"]["x"] = particles[0]["position_m"]["x"] + 20e-6
        err = self.refused(scene, path="insertions[0].explicit_list.particles[1]",
                           limit="guards.max_overlap_ratio")
        self.assertIn("overlaps insertions[0].explicit_list.particles[0]", err)

    def test_a_step_beyond_the_stable_limit_is_refused_unless_forced(self) -> None:
        scene = head_on()
        scene["time_step"] = {"fixed_dt_s": 2e-6}  # about 3 steps of the 6 us contact
        self.refused(scene, path="time_step.fixed_dt_s", limit="stable limit", command="run")
        out = self.dir / "forced.h5"
        result = self.powderdem("run", self.scene_file(scene), "--out", str(out),
                                "--set", "end_time_s=1e-4", "--force-time-step", "--quiet",
                                status=0)
        self.assertIn("warning: time_step.fixed_dt_s", result.stderr)
        with h5py.File(out, "r") as f:
            kinds = [k.decode() if isinstance(k, bytes) else k for k in f["events"]["kind"][:]]
            self.assertIn("warning", kinds)

    def test_energy_growth_with_nothing_feeding_it_stops_the_run(self) -> None:
        scene = head_on()
        scene["time_step"] = {"fixed_dt_s": 4e-6}  # 1.5 steps per contact: collisions gain energy
        out = self.dir / "growing.h5"
        result = self.powderdem("run", self.scene_file(scene), "--out", str(out),
                                "--force-time-step", "--quiet", status=3)
        self.assertIn("energy grew", result.stderr)

    def test_the_progress_line_never_shows_a_negative_eta(self) -> None:
        scene = small_scenes.settle()
        scene["end_time_s"] = 1e8  # some 6e14 steps: an ETA far beyond what is worth printing
        scene["output"] = {"snapshot_interval_s": 1e4, "series_interval_s": 1e2}
        process = subprocess.Popen([binary(), "run", self.scene_file(scene), "--out",
                                    str(self.dir / "long.h5")], stderr=subprocess.PIPE, text=True)
        try:
            _, err = process.communicate(timeout=4)
        except subprocess.TimeoutExpired:
            process.kill()
            _, err = process.communicate()
        self.assertIn("ETA >100000h", err)
        self.assertNotIn("ETA -", err)


if __name__ == "__main__":
    unittest.main()
