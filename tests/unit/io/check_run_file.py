"""Reads a powderdem run file with h5py and its XDMF sidecar with the standard XML parser.

usage: check_run_file.py RUN.h5 SNAPSHOTS BODIES -- exits non-zero with a message on a mismatch,
77 (skip) when h5py is not installed.
"""
import json
import pathlib
import sys
import xml.etree.ElementTree as ElementTree

try:
    import h5py
except ImportError:
    sys.exit(77)


def check(condition: bool, message: str) -> None:
    if not condition:
        sys.exit(f"check_run_file.py: {message}")


def main() -> None:
    path = pathlib.Path(sys.argv[1])
    snapshots = int(sys.argv[2])
    bodies = int(sys.argv[3])
    with h5py.File(path, "r") as run:
        check(run.attrs["format"] == "powderdem-run", f"format {run.attrs['format']!r}")
        check(run.attrs["format_version"] == 1, "format_version")
        json.loads(run.attrs["scene"])
        names = sorted(run["snapshots"])
        check(names == [f"{k:06d}" for k in range(snapshots)], f"snapshots {names}")
        for name in names:
            group = run["snapshots"][name]
            check(group["position"].shape == (bodies, 3), f"{name}/position {group['position']}")
            check(group["id"].shape == (bodies,), f"{name}/id {group['id']}")
            for dataset in group.values():
                check("unit" in dataset.attrs, f"{dataset.name} has no unit")
        rows = {column.shape for column in run["series"].values()}
        check(len(rows) == 1, f"series columns of different lengths {rows}")
        check(run["series/kinetic_energy"].attrs["unit"] == "J", "kinetic_energy unit")
        kinds = [kind.decode() for kind in run["events/kind"][:]]
        check(kinds == ["phase"], f"event kinds {kinds}")

        grids = ElementTree.parse(path.with_suffix(".xdmf")).getroot().findall(
            "./Domain/Grid/Grid")
        check(len(grids) == snapshots, f"{len(grids)} grids")
        for name, grid in zip(names, grids):
            time = float(grid.find("Time").get("Value"))
            check(time == run["snapshots"][name].attrs["time"], f"grid {name} at {time} s")
            for item in grid.iter("DataItem"):
                file_name, dataset = item.text.strip().split(":")
                check(file_name == path.name, f"file {file_name}")
                check(dataset in run, f"{dataset} is missing")
                shape = tuple(int(d) for d in item.get("Dimensions").split())
                check(run[dataset].shape == shape, f"{dataset} is not {shape}")


if __name__ == "__main__":
    main()
