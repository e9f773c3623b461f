"""``sea export MODEL --out DIR``: the learned feedforward for a controller outside Python.

Writes ``feedforward.json`` (the spline table of ``controllers.TabulatedFeedforward``,
its sign classes, units and, for a position-only feedforward, its potential at the
grid points) and ``feedforward.h``, a dependency-free C header with the same table and
``double sea_ff(double theta, double theta_dot)`` evaluating it exactly as the 1 kHz
Python path does (the same interval, the same Horner order).  Outside the table's
range (+-2 rad, beyond the joint limits) the C function clamps theta to the range;
the Python table falls back to the exact GP there.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import learning  # a lazy package: numpy and the GP load when a model is read
from learning.files import atomic_write

from .common import UsageError, add_overwrite_argument, versions
from .outdir import StagedDir, check_target
from ..protocols.impedance import MODEL_FEATURES, make_feedforward_for

__all__ = ["add_arguments", "export", "c_header"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", type=Path, help="a model file from classify (model.npz or model_sgn.npz)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    add_overwrite_argument(p)
    p.add_argument("--feedforward", choices=("gp", "gp-sgn"), default=None,
                   help="gp (position only) or gp-sgn (default: gp-sgn for a model with sgn(theta_dot), else gp)")


def _table(model: Path, name: str | None):
    if not model.is_file():
        raise UsageError(f"no model file at {str(model)!r}; pass classify's model.npz or model_sgn.npz")
    gp = learning.load_model(model)  # numpy, the GP: imported once the file is checked (learning.model_io)
    name = name or ("gp-sgn" if gp.n_features_in_ == 4 else "gp")
    if name == "gp-sgn" and gp.n_features_in_ != MODEL_FEATURES["gp-sgn"]:
        raise UsageError(f"{str(model)!r} has no sgn(theta_dot) feature; export it as --feedforward gp")
    return make_feedforward_for(name, {name: (gp, model)}).table()


def _c_array(name: str, values) -> str:
    body = ",\n  ".join(", ".join(repr(float(v)) for v in values[k:k + 4]) for k in range(0, len(values), 4))
    return f"static const double {name}[{len(values)}] = {{\n  {body}\n}};\n"


def c_header(table) -> str:
    """The C header text for a ``controllers.FeedforwardTable`` (presentation only)."""
    lines = ["/* Learned feedforward tau_ff (N m) of theta (rad) and the sign of theta_dot (rad/s),",
             f"   exported by sea-testbed: '{table.name}', a cubic spline on {table.n} intervals of",
             f"   {table.step} rad from {table.lo} rad; largest error against the GP mean {table.max_table_error:.2g} N m.",
             "   Dependency-free: include it and call sea_ff(theta, theta_dot). */",
             "#ifndef SEA_FEEDFORWARD_H", "#define SEA_FEEDFORWARD_H", "",
             f"#define SEA_FF_N {table.n}", f"#define SEA_FF_USE_SGN {int(table.use_sgn)}",
             f"static const double SEA_FF_LO = {table.lo!r};", f"static const double SEA_FF_INV_STEP = {table.inv_step!r};",
             f"static const double SEA_FF_DEADBAND = {table.sgn_deadband!r};  /* rad/s */", "",
             _c_array("SEA_FF_GRID", table.grid)]
    for s, label in ((0, "ZERO"), (1, "POS"), (-1, "NEG")):
        if s in table.coefficients:
            for j in range(4):
                lines.append(_c_array(f"SEA_FF_C{j}_{label}", table.coefficients[s][j]))
    pick = ("  const double *c0 = SEA_FF_C0_ZERO, *c1 = SEA_FF_C1_ZERO, *c2 = SEA_FF_C2_ZERO, *c3 = SEA_FF_C3_ZERO;\n")
    if table.use_sgn:
        pick += ("  if (theta_dot > SEA_FF_DEADBAND) { c0 = SEA_FF_C0_POS; c1 = SEA_FF_C1_POS; c2 = SEA_FF_C2_POS; c3 = SEA_FF_C3_POS; }\n"
                 "  else if (theta_dot < -SEA_FF_DEADBAND) { c0 = SEA_FF_C0_NEG; c1 = SEA_FF_C1_NEG; c2 = SEA_FF_C2_NEG; c3 = SEA_FF_C3_NEG; }\n")
    lines += ["/* tau_ff in N m; theta in rad (clamped to the table), theta_dot in rad/s. */",
              "static inline double sea_ff(double theta, double theta_dot) {",
              "  int i = (int)((theta - SEA_FF_LO) * SEA_FF_INV_STEP);",
              "  if (i < 0) { i = 0; theta = SEA_FF_GRID[0]; }",
              "  if (i >= SEA_FF_N) { i = SEA_FF_N - 1; theta = SEA_FF_GRID[SEA_FF_N]; }",
              "  const double dx = theta - SEA_FF_GRID[i];",
              pick.rstrip("\n"),
              "  (void)theta_dot;",
              "  return ((c0[i] * dx + c1[i]) * dx + c2[i]) * dx + c3[i];", "}", "", "#endif", ""]
    return "\n".join(lines)


def export(model: Path, out: Path, name: str | None = None, *, overwrite: bool = False) -> dict:
    """Write feedforward.json and feedforward.h for ``model`` into ``out`` (staged, so
    both or neither appear: scenarios.cli.outdir); returns the JSON content."""
    check_target(Path(out).absolute(), overwrite)  # refused before the table is built
    table = _table(model, name)
    doc = dict(name=table.name, lo_rad=table.lo, step_rad=table.step, inv_step=table.inv_step, n=table.n,
               use_sgn=table.use_sgn, sgn_deadband_rad_s=table.sgn_deadband, max_table_error_Nm=table.max_table_error,
               grid_rad=table.grid.tolist(),
               coefficients={str(s): c.tolist() for s, c in table.coefficients.items()},
               potential_J=None if table.potential is None else table.potential.tolist(),
               evaluation="i = int((theta - lo) * inv_step); dx = theta - grid[i]; "
                          "tau = ((c[0][i] dx + c[1][i]) dx + c[2][i]) dx + c[3][i], c of the sign class of theta_dot",
               units=dict(theta="rad", theta_dot="rad/s", tau="N m", potential="J"), model=str(model),
               versions=versions())
    text = json.dumps(doc, allow_nan=False)
    with StagedDir(out, overwrite=overwrite, what="sea export") as staged:
        atomic_write(staged / "feedforward.json", lambda tmp: Path(tmp).write_text(text))
        atomic_write(staged / "feedforward.h", lambda tmp: Path(tmp).write_text(c_header(table)))
    return doc
