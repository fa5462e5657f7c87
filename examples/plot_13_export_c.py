"""
Exporter: C code
================

C source and header of f (xdot), its Jacobians, the implicit form and the outputs, with a JSON
interface description. Compiling is optional: here ``-O0`` (under 2 s; ``-O2`` takes about 13 s
for a geometry vehicle), then checked against ``model.f`` at random states (relative 1e-12).
"""

import shutil
import tempfile
from pathlib import Path

import glider_casadi as gc

model = gc.build_model(gc.load_vehicle("utp-rectangular"))
out = Path(tempfile.mkdtemp(prefix="glider_c_"))
export = gc.export_c(model, out, compile=shutil.which("cc") is not None, cflags=("-O0",), check_points=5)
print(export)
print(sorted(path.name for path in out.iterdir()))
