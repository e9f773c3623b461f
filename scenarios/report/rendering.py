"""What the rendering experiments (zero-impedance, stiffness) and passivity show: the
learned models' files, the figure, recording.rrd and summary.json of a
:class:`scenarios.protocols.impedance.RenderResult`."""
from __future__ import annotations

from pathlib import Path

from ..cli.common import prepare_out_dir, save_figure, versions, write_json
from ..cli.outdir import final_path
from ..protocols.impedance import MODEL_FILES, RenderResult
from . import classify
from .identify import record

__all__ = ["write_models", "present_rendering", "rendering_presenter", "guard_extra"]


def write_models(models: dict, made, out: Path, progress=None) -> dict:
    """Present the classify run an experiment made (into ``out/classify``); returns
    name -> model file path for the summary."""
    if made is not None:
        classify.present(made, prepare_out_dir(out / "classify"), progress)
    return {n: final_path(out / "classify" / MODEL_FILES[n] if p is None else p) for n, (_, p) in models.items()}


def present_rendering(result: RenderResult, out: Path, *, name: str, figure, figure_file: str, protocol: dict,
                      units: dict, progress=None) -> dict:
    """The rendering experiments' presenter: models, the figure, recording.rrd (the gp
    run, every run's tau_ext, the guard) and summary.json; returns the summary."""
    models = write_models(result.models, result.classify, out, progress)
    save_figure(figure, out / figure_file)
    main_name = "gp" if "gp" in result.runs else next(iter(result.runs))
    extra = {f"/feedforward/{n}/tau_ext": (r.traj.t, r.traj.tau_ext, f"tau_ext ({n})") for n, r in result.runs.items()}
    extra.update(guard_extra(result))
    record(out / "recording.rrd", result.runs[main_name].traj, app=f"sea-{name}", extra=extra)
    summary = dict(scenario=name, seed=result.config.seed, feedforward={n: r.metrics for n, r in result.runs.items()},
                   variants=result.variants, recorded_run=main_name, protocol=protocol, models=models, units=units,
                   files=dict(figure=figure_file, recording="recording.rrd"), versions=versions())
    write_json(out / "summary.json", summary)
    return summary


def rendering_presenter(name: str, figure_file: str, units: dict, figure):
    """``present(result, out, progress)`` of a rendering experiment: ``figure(result)``
    into ``figure_file``, the recording and the summary with the config's protocol."""
    def present(result: RenderResult, out: Path, progress=None) -> dict:
        return present_rendering(result, out, name=name, figure=figure(result), figure_file=figure_file,
                                 protocol=result.config.protocol, units=units, progress=progress)

    present.__doc__ = f"Write {figure_file}, recording.rrd and summary.json; returns the summary."
    return present


def guard_extra(result) -> dict:
    """The first guarded run's tank and scale for the recording (/guard/tank, /guard/scale)."""
    for n, (t, h) in list(result.guard_logs.items())[:1]:
        return {"/guard/tank": (t, h.tank, f"tank level ({n}), J"), "/guard/scale": (t, h.scale, f"residual scale ({n})")}
    return {}
