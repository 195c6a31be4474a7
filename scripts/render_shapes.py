#!/usr/bin/python3
"""Draw each clump shape beside the target it was fitted to (docs/shapes.md).

    scripts/render_shapes.py SHAPE_DIR TARGET_DIR OUT_DIR

SHAPE_DIR holds shape-NN.json (written by `powderdem shapes`), TARGET_DIR the matching
shape-NN-target.stl (`--target-stl`, the target in the shape's frame at d = 1); OUT_DIR gets
shape-NN.png. Also prints each target's extents along the shape's principal axes, to set beside
the clump's elongation and flatness.
"""

import io
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from PIL import Image  # noqa: E402

LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])
STL_RECORD = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def read_binary_stl(path):
    data = path.read_bytes()
    count = int.from_bytes(data[80:84], "little")
    if len(data) != 84 + 50 * count:
        sys.exit(f"{path}: not a binary STL file")
    return np.frombuffer(data, STL_RECORD, count, 84)["corners"].astype(float)


def shaded(triangles, colour):
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    brightness = 0.35 + 0.65 * np.clip(normals @ LIGHT, 0.0, 1.0)
    return np.clip(brightness[:, None] * np.asarray(colour)[None, :], 0.0, 1.0)


def sphere_facets(centres, radii, rings=18, segments=36):
    """Quads of every sphere, less those inside another sphere (hidden in the union)."""
    polar = np.linspace(0.0, np.pi, rings + 1)
    azimuth = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    quads = []
    for u, (centre, radius) in enumerate(zip(centres, radii)):
        p, a = np.meshgrid(polar, azimuth, indexing="ij")
        points = centre + radius * np.stack(
            [np.sin(p) * np.cos(a), np.sin(p) * np.sin(a), np.cos(p)], axis=-1)
        corners = np.stack([points[:-1, :-1], points[1:, :-1], points[1:, 1:], points[:-1, 1:]],
                           axis=2).reshape(-1, 4, 3)
        others = [v for v in range(len(radii)) if v != u]
        if others:
            distance = np.linalg.norm(corners[:, :, None, :] - centres[None, None, others, :],
                                      axis=3)
            hidden = np.any(np.all(distance < radii[others][None, None, :], axis=1), axis=1)
            corners = corners[~hidden]
        quads.append(corners)
    return np.concatenate(quads)


def draw(axes, polygons, colours, limit, title):
    # Edges in the face colour hide the seams that antialiasing leaves between facets.
    axes.add_collection3d(
        Poly3DCollection(polygons, facecolors=colours, edgecolors=colours, linewidths=0.3))
    for set_limits in (axes.set_xlim, axes.set_ylim, axes.set_zlim):
        set_limits(-limit, limit)
    axes.set_box_aspect((1, 1, 1), zoom=1.5)
    axes.view_init(elev=22, azim=-58)
    axes.set_axis_off()
    axes.set_title(title, fontsize=9)


def extents(points):
    span = np.sort(points.max(axis=0) - points.min(axis=0))[::-1]
    return span[1] / span[0], span[2] / span[1]


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    shape_dir, target_dir, out_dir = (pathlib.Path(a) for a in sys.argv[1:])
    out_dir.mkdir(parents=True, exist_ok=True)
    for shape_file in sorted(shape_dir.glob("shape-*.json")):
        shape = json.loads(shape_file.read_text())
        centres = np.array([[s["offset"].get(k, 0.0) for k in "xyz"] for s in shape["spheres"]])
        radii = np.array([s["radius"] for s in shape["spheres"]])
        target = read_binary_stl(target_dir / (shape_file.stem + "-target.stl"))
        limit = max(np.abs(target).max(), np.abs(centres).max() + radii.max())
        figure = plt.figure(figsize=(6.0, 3.0), dpi=100)
        figure.suptitle(f"{shape['name']}: {shape['target']}", fontsize=9)
        draw(figure.add_subplot(1, 2, 1, projection="3d"), target,
             shaded(target, (0.55, 0.75, 0.95)), limit, "target")
        quads = sphere_facets(centres, radii)
        draw(figure.add_subplot(1, 2, 2, projection="3d"), quads,
             shaded(quads[:, :3], (0.95, 0.7, 0.45)), limit, f"{len(radii)} spheres")
        figure.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.88, wspace=0.0)
        out = out_dir / (shape_file.stem + ".png")
        # A palette of 64 colours keeps the committed images at a third of their size.
        rendered = io.BytesIO()
        figure.savefig(rendered, format="png")
        plt.close(figure)
        Image.open(rendered).convert("RGB").quantize(colors=64).save(out, optimize=True)
        elongation, flatness = extents(target.reshape(-1, 3))
        print(f"{shape_file.stem}: target b/a {elongation:.3f}, c/b {flatness:.3f} -> {out}")


if __name__ == "__main__":
    main()
