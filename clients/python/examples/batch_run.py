#!/usr/bin/python3
"""A batch run through the API: what ``powderdem run SCENE --out RUN.h5 --checkpoint CKPT`` does,
but on a running powderdemd.

Creates the run (a scene file or a bundled scene name, with ``--set path=value`` overrides),
steps it to the scene's end time while printing progress, checkpoints it, and reports where the
run's HDF5 file lies and a summary of the final state. With the server's data directory at hand
(``--connection`` names its connection.json), the HDF5 file is opened with h5py and its contents
listed.

    /usr/bin/python3 clients/python/examples/batch_run.py --connection /tmp/pd settle \\
        --set end_time_s=1e-3

Short by default: ``--set end_time_s=...`` decides how much of the scene runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the powderdem package beside us

import powderdem  # noqa: E402
from powderdem.cli import (  # noqa: E402
    Server,
    add_scene_arguments,
    add_server_arguments,
    format_run,
    print_progress,
    scene_source,
)


def describe_hdf5(path: Path) -> None:
    """Summarise the run file: each top-level group's datasets, and how many snapshots it has
    (skipped when h5py is missing)."""
    try:
        import h5py
    except ImportError:
        print("  (h5py not available: not opening the file)")
        return
    with h5py.File(path, "r") as f:
        for name, group in f.items():
            if not isinstance(group, h5py.Group):
                continue
            members = list(group.values())
            snapshots = [m for m in members if isinstance(m, h5py.Group)]
            if snapshots:
                fields = ", ".join(snapshots[-1].keys())
                print(f"  {name + '/':<12} {len(snapshots)} snapshots of {fields}")
            else:
                shapes = ", ".join(f"{m.name.rsplit('/', 1)[-1]} {m.shape}" for m in members)
                print(f"  {name + '/':<12} {shapes}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_server_arguments(parser)
    add_scene_arguments(parser)
    parser.add_argument("--checkpoint", default="final", metavar="NAME")
    args = parser.parse_args()
    if not any(path == "end_time_s" for path, _ in args.overrides):
        args.overrides.append(("end_time_s", 1e-3))  # short unless asked otherwise

    server = Server(args)
    with server.client() as client:
        run = client.create_run(
            **scene_source(args.scene), overrides=args.overrides, run_id=args.run_id
        )
        print(f"created {format_run(run)}")
        began = time.monotonic()
        client.step(run.run_id, until_time_s=run.end_time_s, wait=False)
        final = client.wait(run.run_id, poll_interval_s=0.5, progress=print_progress)
        print(file=sys.stderr)
        wall_s = time.monotonic() - began
        if final.state == "FAILED":
            # The server keeps a failed run queryable but will not checkpoint it.
            print(f"run failed: {final.failure}")
            return 1
        saved = client.checkpoint(run.run_id, args.checkpoint)
        diagnostics = client.query(run.run_id).diagnostics

    print(f"finished  {format_run(final)}")
    print(f"wall time {wall_s:.1f} s ({(final.step - run.step) / wall_s:.0f} steps/s)")
    print(
        f"bodies    {diagnostics.body_count} left, "
        f"{diagnostics.removed_past_end} removed past x_end, "
        f"{diagnostics.removed_outside} escaped; {diagnostics.contact_count} contacts"
    )
    print(
        f"energy    {diagnostics.kinetic_energy_j:.4g} J kinetic; "
        f"mean temperature {diagnostics.mean_temperature_k:.2f} K"
    )
    print(
        f"checkpoint {saved.path} (t = {saved.time_s:.6g} s); "
        f"restore it with: powderdem-client restore {saved.path}"
    )
    if server.info is not None:
        output = server.info.data_dir / final.output_file
        print(f"run file  {output}")
        if output.is_file():
            describe_hdf5(output)
    else:
        print(f"run file  {final.output_file} (in the server's data directory)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (powderdem.ServerError, powderdem.TimeoutError) as error:
        sys.exit(f"error: {error}")
