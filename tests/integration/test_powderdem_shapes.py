"""`powderdem shapes` (engine/cli/shapes_command.cpp): the bundled PA12 library regenerates as
committed, shape files fitted to an ellipsoid and to a mesh, and command lines that are refused.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import tempfile
import unittest
from pathlib import Path

from server_fixture import REPO_ROOT


def binary() -> str:
    path = os.environ.get("POWDERDEM")
    if not path:
        raise unittest.SkipTest("POWDERDEM (the powderdem binary) is not set")
    return path


def numbers(value, prefix=""):
    """Every number of a JSON value by its path, e.g. {'spheres[0].radius': 0.37, ...}."""
    if isinstance(value, dict):
        return {k: v for key, item in value.items() for k, v in numbers(item, f"{prefix}.{key}").items()}
    if isinstance(value, list):
        return {k: v for i, item in enumerate(value) for k, v in numbers(item, f"{prefix}[{i}]").items()}
    return {prefix: value} if isinstance(value, (int, float)) else {}


class PowderdemShapesTest(unittest.TestCase):
    def setUp(self) -> None:
        temporary = tempfile.TemporaryDirectory(prefix="powderdem-shapes-")
        self.addCleanup(temporary.cleanup)
        self.dir = Path(temporary.name)

    def powderdem(self, *args: str, status: int = 0) -> subprocess.CompletedProcess:
        result = subprocess.run([binary(), *args], capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, status, f"powderdem {' '.join(args)}:\n{result.stderr}")
        return result

    def test_the_pa12_library_regenerates_as_committed(self) -> None:
        out = self.powderdem("shapes", "pa12-library", "--out", str(self.dir / "pa12")).stdout
        self.assertIn("| shape-09 |", out)
        committed = sorted((REPO_ROOT / "shapes" / "pa12").glob("*.json"))
        self.assertEqual([p.name for p in committed], [f"shape-{n:02d}.json" for n in range(10)])
        for path in committed:
            expected = json.loads(path.read_text())
            fresh = json.loads((self.dir / "pa12" / path.name).read_text())
            self.assertEqual(fresh["target"], expected["target"])
            self.assertEqual(len(fresh["spheres"]), 10)
            expected_numbers, fresh_numbers = numbers(expected), numbers(fresh)
            self.assertEqual(expected_numbers.keys(), fresh_numbers.keys(), path.name)
            for key, value in expected_numbers.items():
                # Another libm may round a last digit differently; anything more is a change.
                self.assertTrue(math.isclose(fresh_numbers[key], value, rel_tol=1e-6, abs_tol=1e-9),
                                f"{path.name}{key}: {fresh_numbers[key]} != {value}")
        targets = {json.loads(p.read_text())["target"] for p in committed}
        self.assertEqual(len(targets), 10, "ten distinct shapes")

    def test_an_ellipsoid_and_its_own_surface_as_a_mesh_give_the_same_clump(self) -> None:
        ellipsoid, surface, mesh = self.dir / "e.json", self.dir / "e.stl", self.dir / "m.json"
        result = self.powderdem("shapes", "ellipsoid", "--axes", "1.6", "1.2", "1", "--roughness",
                                "0.1", "--seed", "3", "--spheres", "5", "--voxels", "60", "--out",
                                str(ellipsoid), "--target-stl", str(surface), "--name", "grain")
        self.assertIn("sphere  5/5", result.stderr)
        for label in ("volume ratio", "surface deviation", "sphericity", "elongation"):
            self.assertIn(label, result.stdout)
        shape = json.loads(ellipsoid.read_text())
        self.assertEqual(shape["name"], "grain")
        self.assertEqual(shape["target"], "ellipsoid 1.6:1.2:1 roughness 0.1 seed 3")
        self.assertAlmostEqual(shape["volume"], math.pi / 6, places=9)
        self.assertLess(shape["fidelity"]["volume_ratio"], 1.0)
        self.powderdem("shapes", "mesh", str(surface), "--spheres", "5", "--voxels", "60", "--out",
                       str(mesh))
        from_mesh = json.loads(mesh.read_text())
        self.assertEqual(from_mesh["name"], "e")
        self.assertEqual(from_mesh["target"], "mesh e.stl (16128 triangles)")
        # The same solid, voxelised by ray parity instead of analytically, moved and turned.
        self.assertAlmostEqual(from_mesh["fidelity"]["volume_ratio"],
                               shape["fidelity"]["volume_ratio"], delta=0.02)
        self.assertAlmostEqual(from_mesh["surface_area"], shape["surface_area"], delta=0.02)

    def test_bad_command_lines_are_refused_with_the_reason(self) -> None:
        cases = [
            (["shapes", "cube"], "unknown shapes command 'cube'"),
            (["shapes", "ellipsoid", "--out", "x.json"], "needs --axes A B C"),
            (["shapes", "ellipsoid", "--axes", "1", "1", "one", "--out", "x.json"],
             "--axes takes a number, not 'one'"),
            (["shapes", "mesh", "--out", "x.json"], "needs a mesh file"),
            (["shapes", "pa12-library", "--out", "d", "--spheres", "3"],
             "--spheres does not apply to 'shapes pa12-library'"),
        ]
        for args, message in cases:
            self.assertIn(message, self.powderdem(*args, status=2).stderr)
        err = self.powderdem("shapes", "ellipsoid", "--axes", "1", "1", "1", "--spheres", "0",
                             "--out", str(self.dir / "x.json"), status=1).stderr
        self.assertIn("the sphere count must be in [1, 1000], not 0", err)
        err = self.powderdem("shapes", "mesh", str(self.dir / "missing.stl"), "--out",
                             str(self.dir / "x.json"), status=1).stderr
        self.assertIn("missing.stl: cannot read", err)
        self.assertFalse((self.dir / "x.json").exists())


if __name__ == "__main__":
    unittest.main()
