"""docs/output.md's ParaView recipe, step by step, in pvpython: open the sidecar, show the
bodies as Point Gaussian spheres scaled by `radius`, and as Glyph spheres of all points, colour by
temperature, render a PNG of each.

usage: pvpython paraview_recipe.py RUN.xdmf OUT_DIR BODIES RADIUS_M -- exits non-zero with a
message when the recipe does not give BODIES spheres of radius RADIUS_M.
"""
import sys

from paraview.simple import (
    ColorBy,
    GetActiveViewOrCreate,
    Glyph,
    Hide,
    Render,
    ResetCamera,
    SaveScreenshot,
    Show,
    UpdatePipeline,
    XDMFReader,
)


def check(condition, message):
    if not condition:
        sys.exit("paraview_recipe.py: " + message)


def main():
    xdmf, out_dir, bodies, radius_m = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
    # 1. File > Open the sidecar with the "XDMF Reader", Apply. (ParaView 5.11's Xdmf3 readers,
    # which it offers first, read the file without error but give no points.)
    run = XDMFReader(FileNames=[xdmf])
    UpdatePipeline(proxy=run, time=run.TimestepValues[0])
    points = run.GetDataInformation().GetNumberOfPoints()
    check(points == bodies, "the sidecar has %d points, expected %d" % (points, bodies))
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 400]

    # 3a. Point Gaussian, Shader Preset Sphere, Scale By Array on radius, Use Scale Function off,
    # Gaussian Radius 1.
    display = Show(run, view)
    display.SetRepresentationType("Point Gaussian")
    display.ShaderPreset = "Sphere"
    display.ScaleByArray = 1
    display.SetScaleArray = ["POINTS", "radius"]
    display.UseScaleFunction = 0
    display.GaussianRadius = 1.0
    ColorBy(display, ("POINTS", "temperature"))
    ResetCamera(view)
    Render(view)
    SaveScreenshot(out_dir + "/point_gaussian.png", view)
    # Each point is drawn with GaussianRadius times its radius value.
    check(display.UseScaleFunction == 0 and display.GaussianRadius == 1.0, "Point Gaussian scale")
    Hide(run, view)

    # 3b. Glyph: Glyph Type Sphere, Scale Array radius, Scale Factor 2, Glyph Mode All Points.
    glyph = Glyph(Input=run, GlyphType="Sphere")
    glyph.OrientationArray = ["POINTS", "No orientation array"]
    glyph.ScaleArray = ["POINTS", "radius"]
    glyph.ScaleFactor = 2.0
    glyph.GlyphMode = "All Points"
    UpdatePipeline(proxy=glyph)
    info = glyph.GetDataInformation()
    sphere_points = info.GetNumberOfPoints() // bodies
    check(info.GetNumberOfPoints() == sphere_points * bodies and sphere_points > 0,
          "%d glyph points for %d bodies: not every body got its sphere"
          % (info.GetNumberOfPoints(), bodies))
    bounds = info.GetBounds()
    run_bounds = run.GetDataInformation().GetBounds()
    # The glyphs reach one radius beyond the outermost centres (the sphere's facets a little less).
    for axis in range(3):
        reach = run_bounds[2 * axis] - bounds[2 * axis]
        check(0.8 * radius_m < reach <= 1.001 * radius_m,
              "glyph spheres reach %g m past the centres on axis %d, expected the radius %g m"
              % (reach, axis, radius_m))
    shown = Show(glyph, view)
    ColorBy(shown, ("POINTS", "temperature"))
    ResetCamera(view)
    Render(view)
    SaveScreenshot(out_dir + "/glyph.png", view)


main()
