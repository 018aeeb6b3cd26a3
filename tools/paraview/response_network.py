"""Renders the response network of a `granresp respond --dump-every N` run from its VTK
output, with ParaView (pvpython), off screen:

    xvfb-run -a pvpython tools/paraview/response_network.py R/dump OUT.png [TITLE]

R/dump holds the frames of the first point's loaded run (grains-<step>.vtp,
contacts-<step>.vtp, series.pvd); the last frame is drawn: every contact as a line from
grain centre to grain centre coloured by `dfn`, the change of its normal force against the
unloaded reference (diverging map, symmetric about 0, clipped at half the largest change so
that the far field shows), and every grain as a circle of its radius. Debian's ParaView 5.11
renders through X (no EGL or OSMesa build), hence the virtual X server of `xvfb-run`.
"""

import glob
import os
import sys

from paraview.simple import (XMLPolyDataReader, Glyph, Show, Text, GetActiveViewOrCreate,
                             GetColorTransferFunction, GetScalarBar, SaveScreenshot, ColorBy)
from paraview import servermanager

dump, png = sys.argv[1], sys.argv[2]
title = sys.argv[3] if len(sys.argv) > 3 else ""
last = sorted(glob.glob(os.path.join(dump, "contacts-*.vtp")))[-1]
step = os.path.basename(last)[len("contacts-"):-len(".vtp")]
contacts = XMLPolyDataReader(FileName=[last])
grains = XMLPolyDataReader(FileName=[os.path.join(dump, f"grains-{step}.vtp")])

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [2400, 720]
view.Background = [1, 1, 1]
view.OrientationAxesVisibility = 0
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass

circles = Glyph(Input=grains, GlyphType="2D Glyph")
circles.GlyphType.GlyphType = "Circle"
circles.ScaleArray = ["POINTS", "radius"]
circles.ScaleFactor = 2.0  # the 2D glyph has unit diameter
circles.GlyphMode = "All Points"
cd = Show(circles, view)
ColorBy(cd, None)
cd.AmbientColor = cd.DiffuseColor = [0.72, 0.72, 0.72]
cd.LineWidth = 1.0

dfn = servermanager.Fetch(contacts).GetCellData().GetArray("dfn")
lo, hi = dfn.GetRange()
top = 0.5 * max(abs(lo), abs(hi))
ld = Show(contacts, view)
ColorBy(ld, ("CELLS", "dfn"))
lut = GetColorTransferFunction("dfn")
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(-top, top)
ld.LineWidth = 3.0
ld.SetScalarBarVisibility(view, True)
bar = GetScalarBar(lut, view)
bar.Title = "dfn = fn - fn of the reference (force units)"
bar.ComponentTitle = ""
bar.TitleColor = bar.LabelColor = [0, 0, 0]
bar.Orientation = "Horizontal"
bar.WindowLocation = "Any Location"
bar.Position = [0.62, 0.02]
bar.ScalarBarLength = 0.3
if title:
    t = Text(Text=title)
    td = Show(t, view)
    td.Color = [0, 0, 0]
    td.FontSize = 28
    td.WindowLocation = "Upper Center"

# The layer's box: x in [0, W) (lines across the seam reach a little beyond), y of the grains.
(x0, x1, y0, y1, _, _) = servermanager.Fetch(grains).GetBounds()
aspect = view.ViewSize[0] / view.ViewSize[1]
view.InteractionMode = "2D"
view.CameraParallelProjection = 1
view.CameraFocalPoint = [0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0]
view.CameraPosition = [0.5 * (x0 + x1), 0.5 * (y0 + y1), 100.0]
view.CameraViewUp = [0.0, 1.0, 0.0]
view.CameraParallelScale = 1.04 * 0.5 * (x1 - x0 + 2.0) / aspect
SaveScreenshot(png, view, ImageResolution=view.ViewSize, TransparentBackground=0)
print(f"wrote {png} from {last} (dfn from {lo:.4g} to {hi:.4g}, colours clipped at +-{top:.4g})")
