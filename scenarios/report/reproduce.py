"""``sea reproduce``: the whole paper in one command, with a report.

identify -> classify -> zero-impedance, stiffness, passivity, payload-switch, and the two-joint arm, each into
``OUT/NAME/``, then ``OUT/REPORT.md``: every figure and our numbers beside the
paper's (docs/design.md section 1, claims C1-C7).
"""
from __future__ import annotations

import time
from pathlib import Path

from .. import arm
from .. import classify
from .. import identify
from .. import passivity
from .. import payload_switch
from .. import stiffness
from .. import zero_impedance
from ..cli.common import Progress, atomic_write, check_seed, prepare_out_dir, versions, write_json
from ..cli.outdir import StagedDir
from ..protocols.classify import PAPER, unseen_datasets
from ..cli.registry import scenario
from ..protocols.tuning import CLASSIFIER_SEEDS, describe

__all__ = ["reproduce", "report_markdown", "UNSEEN_SEEDS"]

ORDER = ("identify", "classify", "zero-impedance", "stiffness", "passivity")
#: Identification seeds the classifier's defaults were not tuned on (``scenarios.protocols.tuning``).
UNSEEN_SEEDS, QUICK_UNSEEN_SEEDS = range(100, 110), range(100, 102)


def reproduce(out: Path, *, quick: bool = False, seed: int = 0, progress: Progress | None = None,
              overwrite: bool = False) -> dict:
    """Run every scenario; returns {name: summary}; writes ``REPORT.md``.  ``out`` is one
    unit (:mod:`scenarios.cli.outdir`): it appears, whole, only when everything is written."""
    check_seed(seed)
    progress = progress or Progress("reproduce")
    with StagedDir(out, overwrite=overwrite, what="sea reproduce") as staged:
        summaries = _reproduce(staged, quick=quick, seed=seed, progress=progress)
    progress.note(f"reproduce: done -> {Path(out) / 'REPORT.md'}")
    return summaries


def _reproduce(out: Path, *, quick: bool, seed: int, progress: Progress) -> dict:
    summaries, wall = {}, {}
    t_all = time.perf_counter()

    def step(name, config):
        t0 = time.perf_counter()
        progress.note(f"== {name}")
        s = scenario(name)
        summaries[name] = s.present(s.RUN(config, progress), prepare_out_dir(out / name), progress)
        wall[name] = time.perf_counter() - t0

    step("identify", identify.IdentifyConfig(seed=seed))
    step("classify", classify.ClassifyConfig(seed=seed, dataset=out / "identify" / "dataset.npz"))
    t0 = time.perf_counter()
    seeds = QUICK_UNSEEN_SEEDS if quick else UNSEEN_SEEDS
    summaries["classify-unseen"] = unseen_datasets(seeds, progress=progress)
    write_json(out / "classify" / "unseen_datasets.json", summaries["classify-unseen"])
    wall["classify-unseen"] = time.perf_counter() - t0
    # the paper's fixed protocol: its size is known (at most about 1.3 GB and 70 s, the full
    # passivity run; docs/cli.md section 4), so the per-scenario size limits do not apply
    models = dict(gp_model=out / "classify" / "model.npz", gp_sgn_model=out / "classify" / "model_sgn.npz",
                  seed=seed, quick=quick, allow_large=True)
    step("zero-impedance", zero_impedance.ZeroImpedanceConfig(**models))
    step("stiffness", stiffness.StiffnessConfig(**models))
    step("passivity", passivity.PassivityConfig(**models))
    step("payload-switch", payload_switch.PayloadSwitchConfig(seed=seed, quick=quick))
    step("arm", arm.ArmConfig(seed=seed, quick=quick))
    wall["total"] = time.perf_counter() - t_all
    text = report_markdown(summaries, wall, quick=quick, seed=seed)
    atomic_write(out / "REPORT.md", lambda tmp: Path(tmp).write_text(text))
    write_json(out / "reproduce.json", dict(wall_time_s=wall, quick=quick, seed=seed, versions=versions()))
    progress.note(f"reproduce: {wall['total']:.1f} s")
    return summaries


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def report_markdown(s: dict, wall: dict, *, quick: bool, seed: int) -> str:
    """REPORT.md from the scenario summaries (presentation only)."""
    lines = (_claims(s, wall, quick=quick, seed=seed) + _passivity_table(s) + _transparency(s)
             + _classification(s) + _payload_modes(s) + _arm(s) + _figures_and_wall_time(wall))
    return "\n".join(lines)


def _claims(s: dict, wall: dict, *, quick: bool, seed: int) -> list[str]:
    """The header and the table of claims C1-C7 beside the paper's."""
    hp = s["classify"]["hyperparameters"]
    zi, st = s["zero-impedance"]["feedforward"], s["stiffness"]["feedforward"]
    pa, ho = s["passivity"]["feedforward"], s["classify"]["heldout_torque_rmse_Nm"]
    lines = [
        "# Reproduction report: Haninger & Tomizuka, nonparametric inverse dynamics for interactive robots",
        "",
        f"Simulated series-elastic actuator (`models/scene.xml` with `models/actuator.xml`), seed {seed}"
        + (", **quick mode** (shorter runs)" if quick else "") + f". Wall time {wall['total']:.1f} s.",
        "Every number below is read from the scenarios' `summary.json`; units N m, rad, J.",
        "",
        "## Claims beside the paper",
        "",
        "| # | claim | paper | this testbed |",
        "|---|---|---|---|",
    ]
    lines += _c1_rows(s, seed)
    ls = ", ".join(f"{v:.3g}" for v in hp["lengthscale"])
    lines.append(f"| C2 | GP parameters (Table I) | l = .42, sigma_y = .05, sigma_n = .14, Sigma_d = .07 "
                 f"(normalisation not stated) | l = [{ls}] ({', '.join(hp['feature_names'])}), sigma_y = "
                 f"{hp['sigma_y']:.3g} N m, sigma_n = {hp['sigma_n']:.3g} N m, sigma_d = {hp['sigma_d']:.3g} N m "
                 "(standard deviations, physical units) |")
    if ho:
        lines.append(f"| C3 | sgn(theta_dot) feature helps with Coulomb friction | qualitative | held-out torque "
                     f"RMSE {ho['rmse_nominal_state']:.4f} N m without, {ho['rmse_augmented_state']:.4f} N m with |")
    lines.append("| C4 | GP renders zero impedance better than no model | qualitative | RMS interaction torque: "
                 + ", ".join(f"{n} {v['rms_interaction_torque']:.3f}" for n, v in zi.items()) + " N m |")
    lines.append("| C5 | GP renders K_imp = 3.5 better | qualitative | slope (RMS line error): "
                 + ", ".join(f"{n} {v['stiffness_slope']:.2f} ({v['rms_line_error']:.3f})" for n, v in st.items())
                 + " |")
    pp = s["passivity"]["protocol"]
    lines.append(f"| C6 | passive under mallet impacts | qualitative | {pp['sequences']} strike sequences x "
                 f"{pp['strikes_per_sequence']} strikes, a wall push-and-release, {len(pp['ring_down']['states'])} free "
                 "ring-downs; passive only if every interval check and ring-down passes (tol "
                 f"{s['passivity']['tol_J']} J): "
                 + ", ".join(f"{n}: {'passive' if v['passive'] else 'ACTIVE'}" for n, v in pa.items()) + " |")
    c7 = s["passivity"].get("c7")
    if c7:
        lines.append("| C7 | position-only GP feedforward is passive (storage function) | proof | wall run to +-1 rad, "
                     "dissipation over every interval with the storage potential: "
                     + ", ".join(f"{n} {'passes' if v['passive'] else 'fails'} ({v['max_violation_J']:.3g} J)"
                                 for n, v in c7.items()) + " |")
    return lines


def _c1_rows(s: dict, seed: int) -> list[str]:
    """Claim C1 on unseen identification runs and on this run's dataset."""
    c = s["classify"]["confusion"]
    lines = []
    u = s.get("classify-unseen")
    if u:
        lines.append(
            f"| C1 | perturbed samples separated, on {len(u['seeds'])} identification runs the method never saw "
            f"(seeds {u['seeds'][0]}-{u['seeds'][-1]}; {u['features']} state) | {_pct(PAPER['unperturbed_kept_rate'])} kept, "
            f"{_pct(PAPER['perturbed_caught_rate'])} caught | kept {_pct(u['kept_rate']['mean'])} mean "
            f"[{_pct(u['kept_rate']['min'])}, {_pct(u['kept_rate']['max'])}], caught {_pct(u['caught_rate']['mean'])} "
            f"mean [{_pct(u['caught_rate']['min'])}, {_pct(u['caught_rate']['max'])}]; "
            f"{u['datasets_beating_paper_on_both']} of {len(u['seeds'])} beat the paper on both rates |")
    if c is not None:
        kept = c["unperturbed_kept"] / c["unperturbed_total"]
        caught = (c["perturbed_total"] - c["perturbed_kept"]) / c["perturbed_total"]
        lines.append(
            f"| C1 | the same, on this run's dataset (seed {seed}; seeds {describe(CLASSIFIER_SEEDS)} were used for tuning) | "
            f"{PAPER['unperturbed_kept']}/{PAPER['unperturbed_total']} kept ({_pct(PAPER['unperturbed_kept_rate'])}), "
            f"{PAPER['perturbed_kept']}/{PAPER['perturbed_total']} perturbed kept ({_pct(PAPER['perturbed_caught_rate'])} caught) | "
            f"{c['unperturbed_kept']}/{c['unperturbed_total']} kept ({_pct(kept)}), "
            f"{c['perturbed_kept']}/{c['perturbed_total']} perturbed kept ({_pct(caught)} caught) |")
    return lines


def _passivity_table(s: dict) -> list[str]:
    """Which check decided each passivity verdict."""
    pa = s["passivity"]["feedforward"]
    lines = []
    lines += ["", "## Passivity verdicts (which check decided)", "",
              "| feedforward | verdict | decided by | worst strike interval (J) | worst output-strict (J) | "
              "ring-downs decayed |", "|---|---|---|---|---|---|"]
    for n, v in pa.items():
        rd = v["ring_down"]
        lines.append(f"| {n} | {'passive' if v['passive'] else 'ACTIVE'} | {'; '.join(v['decided_by'])} | "
                     f"{v['max_interval_violation']:.3g} | {v['max_strict_violation']:.3g} | "
                     f"{sum(r['decayed'] for r in rd)}/{len(rd)} |")
    return lines


def _transparency(s: dict) -> list[str]:
    """The guard's transparency, and plainly how gp compares with analytic."""
    zi, st = s["zero-impedance"]["feedforward"], s["stiffness"]["feedforward"]
    pa = s["passivity"]["feedforward"]
    lines = []
    guarded = [n for n in zi if "+" in n]
    if guarded:
        lines += ["", "## Transparency kept by the guard", "",
                  "| feedforward | zero-impedance RMS torque (N m) | stiffness RMS line error (N m) |", "|---|---|---|"]
        for n in guarded:
            plain = n.split("+")[0]
            lines.append(f"| {plain} unguarded / {n} | {zi[plain]['rms_interaction_torque']:.3f} / "
                         f"{zi[n]['rms_interaction_torque']:.3f} | {st[plain]['rms_line_error']:.3f} / "
                         f"{st[n]['rms_line_error']:.3f} |")
    if {"gp", "analytic", "gp-sgn"} <= set(zi) and {"gp", "analytic", "gp-sgn"} <= set(st):
        lines += ["", "**Plainly:** the position-only `gp` (the feedforward the passivity argument of Sec. VI covers) "
                  f"renders zero impedance with {zi['gp']['rms_interaction_torque']:.3f} N m against "
                  f"{zi['analytic']['rms_interaction_torque']:.3f} N m for the analytic gravity model with a 10 % mass "
                  f"error, and the stiffness with a {st['gp']['rms_line_error']:.3f} against "
                  f"{st['analytic']['rms_line_error']:.3f} N m line error: "
                  + ("no better than the hand-made model. " if zi['gp']['rms_interaction_torque'] >= zi['analytic']['rms_interaction_torque']
                     else "slightly better than the hand-made model. ")
                  + f"All of the gain beyond it comes from `gp-sgn` ({zi['gp-sgn']['rms_interaction_torque']:.3f} / "
                  f"{st['gp-sgn']['rms_line_error']:.3f} N m), whose learned Coulomb band makes the loop "
                  + ("active (it keeps oscillating after a release)" if not pa.get("gp-sgn", {}).get("passive", True) else "passive here")
                  + (f"; behind the energy tank it stays passive at {zi['gp-sgn+tank']['rms_interaction_torque']:.3f} / "
                     f"{st['gp-sgn+tank']['rms_line_error']:.3f} N m." if "gp-sgn+tank" in zi and "gp-sgn+tank" in st else ".")]
    return lines


def _classification(s: dict) -> list[str]:
    """Fig. 5's confusion counts for the method and the baselines, held-out errors."""
    c, ho, base = (s["classify"][k] for k in ("confusion", "heldout_torque_rmse_Nm", "baselines"))
    lines = []
    lines += ["", "## Classification (paper Fig. 5)", ""]
    if c is not None:
        lines += ["| method | unperturbed kept | perturbed caught |", "|---|---|---|"]
        for fs, cc in s["classify"]["confusion_by_features"].items():
            lines.append(f"| multimodal GP, {fs} state | {cc['unperturbed_kept']}/{cc['unperturbed_total']} "
                         f"({_pct(cc['unperturbed_kept_rate'])}) | {cc['perturbed_total'] - cc['perturbed_kept']}/"
                         f"{cc['perturbed_total']} ({_pct(cc['perturbed_caught_rate'])}) |")
        for n, b in base.items():
            cc = b["confusion"]
            lines.append(f"| baseline: {n} | {cc['unperturbed_kept']}/{cc['unperturbed_total']} "
                         f"({_pct(cc['unperturbed_kept_rate'])}) | {cc['perturbed_total'] - cc['perturbed_kept']}/"
                         f"{cc['perturbed_total']} ({_pct(cc['perturbed_caught_rate'])}) |")
    if ho:
        lines += ["", f"Held-out torque RMSE on {ho['test_set']} ({ho['samples']} samples): nominal state "
                      f"{ho['rmse_nominal_state']:.4f}, augmented {ho['rmse_augmented_state']:.4f}; baselines on the "
                      f"{s['classify']['features']} state: one GP on all data {ho['rmse_single_gp_no_separation']:.4f}, "
                      f"residual threshold {ho['rmse_residual_threshold']:.4f} N m."]
    return lines


def _payload_modes(s: dict) -> list[str]:
    """The payload-switch experiment: modes learned without labels, tracked online."""
    p = s.get("payload-switch")
    if p is None:
        return []
    ff, lat, ps = p["feedforward"], p["detection_latency_ms"], p["passivity"]
    lines = ["", "## Payload modes (beyond the paper: K modes learned and tracked online)", "",
             f"Modes learned from an identify run with payloads 0, 0.3, 0.6 kg: label accuracy "
             f"{_pct(p['learning'].get('mode_accuracy') or float('nan'))}. Zero impedance while the payload "
             "changes; RMS interaction torque (N m):", "", "| feedforward | RMS |", "|---|---|"]
    lines += [f"| {n} | {v['rms_interaction_torque']:.4f} |" for n, v in ff.items()]
    lines += ["", f"Switching / oracle {p['ratios']['switching_over_oracle']:.2f} (target <= 1.2), switching / pooled "
                  f"{p['ratios']['switching_over_pooled']:.2f} (target < 0.6); detection latency median "
                  f"{lat['median']:.0f} ms, worst {lat['max']:.0f} ms over {lat['switches_counted']} changes made "
                  f"where |sin theta| > 0.3 (target median <= 300 ms); false switches "
                  f"{p['false_switches_per_minute']:.2f} per minute (target <= 1).",
              "", "Passivity over the whole run, a payload's compensation potential travelling with it and each "
                  f"mount booked as a port of its own (interval check, tol {ps['oracle']['tolerance_J']} J; docs/modes.md): "
              + ", ".join(f"{n} {'passive' if v['passive'] else 'ACTIVE'} ({v['worst_violation_J']:.3f} J)"
                          for n, v in ps.items())
              + f". The mounts moved {ps['oracle']['mount_energy_J']:+.3f} J.",
              "", "![payload switch](payload-switch/payload_switch.png)"]
    return lines


def _arm(s: dict) -> list[str]:
    """The two-joint arm (docs/arm.md sections 9-12): separation, rendering and passivity at the tip."""
    a = s.get("arm")
    if a is None:
        return []
    sep, z, k = a["separation"], a["zero_impedance"]["rms_force_N"], a["stiffness"]
    lines = ["", "## The two-joint arm (beyond the paper: n joints, docs/arm.md)", "",
             f"Perturbed samples of an identification run with tip pushes ({sep['samples']} samples, "
             f"{sep['perturbed']} pushed), one label per sample shared by the joints: kept "
             f"{_pct(sep['sem']['kept'])}, caught {_pct(sep['sem']['caught'])} (the model told the true nominal "
             f"set: {_pct(sep['oracle']['kept'])}, {_pct(sep['oracle']['caught'])}). Zero impedance at the tip, "
             "RMS force (N), the learned potential against the analytic gravity with every mass 10 % off:", "",
             "| feedforward | RMS force at the tip (N) |", "|---|---|"]
    lines += [f"| {n} | {v:.3f} |" for n, v in z.items()]
    w_c, w_r = k["eigenvalues_commanded_N_m"], k["eigenvalues_rendered_N_m"]
    lines += ["", f"Cartesian stiffness commanded with eigenvalues {w_c[1]:.0f} and {w_c[0]:.0f} N/m, stiff axis at "
                  f"{k['angle_commanded_deg']:.0f} deg: rendered {w_r[1]:.1f} and {w_r[0]:.1f} N/m at "
                  f"{k['angle_rendered_deg']:.2f} deg (errors {100 * k['eigenvalue_errors'][1]:+.1f} %, "
                  f"{100 * k['eigenvalue_errors'][0]:+.1f} %, {k['angle_error_deg']:+.2f} deg).",
              "", "Passivity at the tip (docs/arm.md section 12: joint impedance about a set pose, tip strikes, "
                  "a wall, two ring-downs; the interval check, tol 0.01 J; `curl` is a planted non-conservative "
                  "field, the tanks hold it):", "",
              "| feedforward | verdict | worst interval (J) |", "|---|---|---|"]
    pa = a.get("passivity", {})
    for n, ok in pa.get("passive", {}).items():
        worst = max(r["max_violation_J"] for r in pa["runs"][n].values())
        lines.append(f"| {n} | {'passive' if ok else 'ACTIVE'} | {worst:.3g} |")
    lines += ["", "![arm](arm/arm.png)"]
    return lines


def _figures_and_wall_time(wall: dict) -> list[str]:
    lines = []
    lines += ["", "![Fig. 5](classify/fig5_classification.png)", "",
              "![Fig. 6](classify/fig6_model_nominal.png)", "", "![Fig. 7](classify/fig7_model_augmented.png)", "",
              "## Identification run", "", "![identification](identify/identification.png)", "",
              "## Zero impedance (paper Fig. 8)", "", "![Fig. 8](zero-impedance/zero_impedance.png)", "",
              "## Pure stiffness K_imp = 3.5 (paper Fig. 9)", "", "![Fig. 9](stiffness/stiffness.png)", "",
              "## Impulse passivity (paper Fig. 10)", "", "![Fig. 10](passivity/passivity.png)", "",
              "![margins](passivity/passivity_margins.png)", "", "![ring-downs](passivity/ringdown.png)", "",
              "![tank](passivity/tank.png)", "", "![C7](passivity/c7_wall.png)", "",
              "## Wall time", "", "| scenario | s |", "|---|---|"]
    lines += [f"| {k} | {v:.1f} |" for k, v in wall.items()]
    lines += ["", "Recordings: `sea view DIR/NAME` opens `DIR/NAME/recording.rrd` in the Rerun viewer.", ""]
    return lines
