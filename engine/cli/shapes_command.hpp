#pragma once
// `powderdem shapes`: clump shape files fitted to ellipsoids, meshes or the bundled PA12 library.

namespace powderdem::cli {

inline constexpr const char* kShapesUsage =
    "  powderdem shapes ellipsoid --axes A B C [--roughness R] [--seed S] [SHAPE OPTIONS]\n"
    "  powderdem shapes mesh FILE.stl|FILE.obj [SHAPE OPTIONS]\n"
    "    SHAPE OPTIONS: --out FILE.json [--name NAME] [--spheres N] [--coverage F] [--voxels V]\n"
    "                   [--target-stl FILE.stl]\n"
    "  powderdem shapes pa12-library --out DIR [--target-stl DIR]\n"
    "A, B, C: the ellipsoid's semi-axes (only their ratios matter); R: RMS relative roughness\n"
    "(0 to 0.3, default 0); S: its seed (default 1); N: spheres (default 10); F: stop once this\n"
    "share of the target is covered (default 1: place all N); V: voxels along the longest side\n"
    "(default 100); --target-stl: the target's surface in the shape's frame, for drawing.\n"
    "pa12-library writes the bundled library shapes/pa12 (DIR/shape-00.json ... shape-09.json).\n";

// `arguments` and `count`: what follows "shapes" on the command line. Throws UsageError.
int run_shapes_command(int count, char** arguments);

}  // namespace powderdem::cli
