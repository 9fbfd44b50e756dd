"""The paper's charts from a results file, as PNG files (matplotlib, Agg backend, no display needed).

- ``success_<level>.png`` (Fig. 4 for ``low``, Fig. 5 for ``high``): success rate per object and strategy,
  bars with 90 % Clopper-Pearson intervals, trials per bar under it;
- ``tradeoff_<object>_<level>.png`` (Fig. 6): average number of actions against actual success, one line
  per strategy through its target successes;
- ``selection_time.png``: time to choose the first action against search depth (log scale);
- ``reliability.png``: the reliability diagram of the final grasps, measured success against predicted success
  (``1 - final risk``) per bin, with 90 % Clopper-Pearson intervals, n, the diagonal and the +-5-point band of
  issue 16's goal, a panel per robot (:mod:`wrt_drake.experiments.calibration`);
- ``bumps.png``: how often and how far the probes really moved each object, against the transition
  model's ``p_bump`` and ``sigma_stay`` (from the true poses every step records);
- ``summary.json``: the tables plotted (see :mod:`wrt_drake.experiments.stats`), with the interval method;
- ``summary.md``: the same tables in Markdown, with the paper's claims judged on them
  (:mod:`wrt_drake.experiments.paper_bar`), the calibration table and the cap report;
- ``trials.csv.gz``: one row per trial (identity, seeds, true pose, WRT and risk per step, outcome, wall
  time, commit; :mod:`wrt_drake.experiments.trial_table`), small enough to commit beside the figures.

A folder without ``results.jsonl`` but with ``trials.csv.gz`` (a committed campaign) is drawn from the trial
table (:mod:`wrt_drake.experiments.table_records`): everything but ``selection_time.png`` and ``bumps.png``,
which need the steps; their tables (and the code table, which the trial table holds without versions) are
kept from the ``summary.json`` already in the figures folder, if there is one, and the trial table is not
rewritten.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from wrt_drake.cache import atomic_write_text
from wrt_drake.experiments.paper_bar import summary_markdown
from wrt_drake.experiments.results import read_results, results_path
from wrt_drake.experiments.trial_table import write_trial_table
from wrt_drake.belief.transition import POSE_METRIC_M_PER_RAD, BumpModel
from wrt_drake.experiments.calibration import MIN_GRASPS, TOLERANCE, cap_table, reliability_table
from wrt_drake.experiments.paper_bar import FIG6_CELL, check_tradeoff_claims
from wrt_drake.experiments.stats import (CONFIDENCE, INTERVAL_METHOD, bump_table, selection_time_table,
                                         strategy_sort_key, success_table, tradeoff_cells, tradeoff_table)
from wrt_drake.experiments.table_records import TABLE_NAME, records_from_table

_LEVEL_TEXT = {"low": "low uncertainty (1 cm, 1 cm, 3 deg)", "high": "high uncertainty (5 cm, 5 cm, 30 deg)",
               "none": "known pose"}
_FIGURE_NUMBER = {"low": "Fig. 4", "high": "Fig. 5"}
_INTERVAL_TEXT = f"bars: {int(CONFIDENCE * 100)}% {INTERVAL_METHOD} confidence interval"


def _figure(width_in: float, height_in: float):
    from matplotlib.figure import Figure
    return Figure(figsize=(width_in, height_in), dpi=110, layout="constrained")


def _colours(names):
    from matplotlib import colormaps
    palette = colormaps["tab10"]
    return {name: palette(i % 10) for i, name in enumerate(names)}


def success_chart(rows: list[dict], level: str, path: Path) -> Path:
    """Grouped bars: one group per object, one bar per strategy (rows of one level of :func:`success_table`)."""
    objects = list(dict.fromkeys(r["object"] for r in rows))
    strategies = sorted(dict.fromkeys(r["strategy"] for r in rows), key=strategy_sort_key)
    colours = _colours(strategies)
    fig = _figure(max(6.5, 1.0 * len(objects) + 3.0), 4.8)
    ax = fig.add_subplot()
    width = 0.8 / len(strategies)
    for j, strategy in enumerate(strategies):
        for i, name in enumerate(objects):
            row = next((r for r in rows if r["object"] == name and r["strategy"] == strategy), None)
            if row is None:
                continue
            x = i - 0.4 + width * (j + 0.5)
            rate = 100 * row["success_rate"]
            ax.bar(x, rate, width * 0.92, color=colours[strategy], label=strategy if i == 0 else None)
            ax.errorbar(x, rate, yerr=[[rate - 100 * row["lower"]], [100 * row["upper"] - rate]], color="black",
                        capsize=2.5, linewidth=1)
            ax.text(x, 100 * row["upper"] + 1.5, f"n={row['trials']}", rotation=90, ha="center", va="bottom",
                    fontsize=6.5)
    ax.set_xticks(range(len(objects)), [o.replace("_", " ") for o in objects], rotation=25, ha="right")
    ax.set_ylim(0, 118)
    ax.set_yticks(range(0, 101, 20))
    ax.set_ylabel("successful grasps (%)")
    target = rows[0]["target_success"] if rows else 0.9
    number = _FIGURE_NUMBER.get(level, "Fig.")
    ax.set_title(f"{number}: success per object and strategy\n{_LEVEL_TEXT.get(level, level)}, "
                 f"target success {100 * target:.0f}%", fontsize=10)
    ax.legend(loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=8, title="strategy")
    ax.grid(axis="y", alpha=0.3)
    fig.supxlabel(f"Error {_INTERVAL_TEXT}; n = trials per bar.", fontsize=7)
    fig.savefig(path)
    return path


def tradeoff_chart(rows: list[dict], object_name: str, level: str, path: Path) -> Path:
    """Fig. 6: mean actions (x) against success rate (y), a line per strategy through its targets."""
    strategies = sorted(dict.fromkeys(r["strategy"] for r in rows), key=strategy_sort_key)
    colours = _colours(strategies)
    fig = _figure(7.0, 4.8)
    ax = fig.add_subplot()
    for strategy in strategies:
        points = sorted((r for r in rows if r["strategy"] == strategy), key=lambda r: r["target_success"])
        x = np.array([p["mean_actions"] for p in points])
        y = np.array([100 * p["success_rate"] for p in points])
        low = y - np.array([100 * p["lower"] for p in points])
        high = np.array([100 * p["upper"] for p in points]) - y
        ax.errorbar(x, y, yerr=[low, high], color=colours[strategy], marker="o", markersize=4, capsize=2.5,
                    linewidth=1.4, label=strategy)
        for p, xi, yi in zip(points, x, y):
            ax.annotate(f"{100 * p['target_success']:.0f}", (xi, yi), textcoords="offset points", xytext=(4, -9),
                        fontsize=6, color=colours[strategy])
    ax.set_xlabel("average number of actions")
    ax.set_ylabel("successful grasps (%)")
    ax.set_ylim(0, 105)
    most = max((r["mean_actions"] for r in rows), default=1.0)
    ax.set_xlim(0, max(2.0, 1.1 * most + 0.5))
    ax.set_title(f"Fig. 6: actions against success, {object_name.replace('_', ' ')}\n{_LEVEL_TEXT.get(level, level)}",
                 fontsize=10)
    ax.legend(loc="lower right", fontsize=8, title="strategy")
    ax.grid(alpha=0.3)
    fig.supxlabel(f"Point labels: target success (%); error {_INTERVAL_TEXT}.", fontsize=7)
    fig.savefig(path)
    return path


def selection_time_chart(rows: list[dict], path: Path) -> Path:
    """Median time to choose the first action (quartile bars) against depth, a line per search policy."""
    fig = _figure(6.0, 4.2)
    ax = fig.add_subplot()
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    colours = _colours(policies)
    for policy in policies:
        points = sorted((r for r in rows if r["policy"] == policy), key=lambda r: r["depth"])
        depth = [p["depth"] for p in points]
        median = np.array([p["first_median_s"] for p in points])
        low = median - np.array([p["first_q25_s"] for p in points])
        high = np.array([p["first_q75_s"] for p in points]) - median
        ax.errorbar(depth, median, yerr=[low, high], marker="o", capsize=3, color=colours[policy], label=policy)
        for p in points:
            ax.annotate(f"n={p['episodes']}", (p["depth"], p["first_median_s"]), textcoords="offset points",
                        xytext=(5, 4), fontsize=7)
    ax.set_yscale("log")
    ax.set_xlabel("lookahead depth D")
    ax.set_ylabel("time to choose the first action (s)")
    ax.set_xticks(sorted({r["depth"] for r in rows}) or [1])
    ax.set_title("Action selection time against search depth")
    ax.grid(alpha=0.3, which="both")
    if policies:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no search strategy recorded", transform=ax.transAxes, ha="center")
    fig.supxlabel("Markers: median over episodes (all objects and levels); bars: quartiles.", fontsize=7)
    fig.savefig(path)
    return path


def reliability_chart(rows: list[dict], path: Path) -> Path:
    """The reliability diagram: per bin of predicted success, the measured success of the final grasps (90 %
    Clopper-Pearson bars) at the bin's mean predicted success, labelled with n; the diagonal a calibrated
    risk follows and the band of issue 16's goal about it; one panel per robot."""
    robots = list(dict.fromkeys(r["robot"] for r in rows)) or ["(none)"]
    fig = _figure(5.2 * len(robots) + 0.8, 5.0)
    axes = fig.subplots(1, len(robots), squeeze=False)[0]
    for ax, robot in zip(axes, robots):
        points = [r for r in rows if r["robot"] == robot]
        ax.fill_between([0, 1], [-TOLERANCE, 1 - TOLERANCE], [TOLERANCE, 1 + TOLERANCE], color="0.85",
                        label=f"within {100 * TOLERANCE:.0f} points")
        ax.plot([0, 1], [0, 1], color="0.4", linestyle="--", linewidth=1, label="calibrated")
        for judged, colour, label in ((True, "tab:blue", f"bin with n >= {MIN_GRASPS}"),
                                      (False, "tab:gray", f"bin with n < {MIN_GRASPS}")):
            chosen = [p for p in points if p["judged"] == judged]
            if not chosen:
                continue
            x = np.array([p["mean_predicted"] for p in chosen])
            y = np.array([p["measured"] for p in chosen])
            err = [y - np.array([p["lower"] for p in chosen]), np.array([p["upper"] for p in chosen]) - y]
            ax.errorbar(x, y, yerr=err, marker="o", linestyle="none", capsize=3, color=colour, label=label)
            for p in chosen:
                ax.annotate(f"n={p['grasps']}", (p["mean_predicted"], p["measured"]), textcoords="offset points",
                            xytext=(5, -10), fontsize=7)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.set_aspect("equal")
        ax.set_xlabel("predicted success of the final grasp, 1 - risk (bin mean)")
        ax.set_ylabel("measured success")
        ax.set_title(f"{robot}: {sum(p['grasps'] for p in points)} final grasps", fontsize=9)
        ax.grid(alpha=0.3)
        if points:
            ax.legend(fontsize=7, loc="upper left")
        else:
            ax.text(0.5, 0.5, "no final grasp with a risk recorded", transform=ax.transAxes, ha="center")
    fig.suptitle("Reliability of the risk: final grasps of RRG-Goal and RRG-Info", fontsize=10)
    fig.supxlabel(f"Bins of 0.1 in predicted success; error {_INTERVAL_TEXT}.\nAbove the diagonal: the risk "
                  "overstates the failures (pessimistic).", fontsize=7)
    fig.savefig(path)
    return path


def bump_chart(rows: list[dict], path: Path, model: BumpModel = BumpModel()) -> Path:
    """Left: the fraction of probes that moved each object by more than the threshold (90 % intervals), with
    the model's ``p_bump``; right: the root-mean-square motion of the other probes per axis (x, y in mm,
    theta as ``d_p`` mm), with the model's ``sigma_stay``."""
    fig = _figure(10.0, 0.35 * max(len(rows), 6) + 1.6)
    left, right = fig.subplots(1, 2, sharey=True)
    names = [r["object"] for r in rows]
    y = np.arange(len(rows))[::-1]
    if rows:
        rate = np.array([r["moved_fraction"] for r in rows])
        err = [rate - np.array([r["lower"] for r in rows]), np.array([r["upper"] for r in rows]) - rate]
        left.barh(y, rate, xerr=err, capsize=3, color="tab:orange", alpha=0.8)
        for yi, r in zip(y, rows):
            left.annotate(f"{r['moved']}/{r['probes']}", (min(r["upper"], 0.93), yi), xytext=(4, 0),
                          textcoords="offset points", va="center", fontsize=7)
        left.axvline(model.p_bump, color="k", linestyle="--", linewidth=1, label=f"model p_bump = {model.p_bump}")
        width = 0.25
        axes = (("stay_rms_x_m", "x", 1.0), ("stay_rms_y_m", "y", 1.0),
                ("stay_rms_theta_rad", "theta (as d_p)", POSE_METRIC_M_PER_RAD))
        for k, (key, label, scale) in enumerate(axes):
            right.barh(y + (1 - k) * width, [1e3 * scale * r[key] for r in rows], height=width, label=label)
        right.axvline(1e3 * model.sigma_stay, color="k", linestyle="--", linewidth=1,
                      label=f"model sigma_stay = {1e3 * model.sigma_stay:g} mm")
        left.legend(fontsize=7, loc="lower right")
        right.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    else:
        left.text(0.5, 0.5, "no probe with true poses recorded", transform=left.transAxes, ha="center")
    left.set_yticks(y, names)
    left.set_xlim(0, 1)
    threshold = rows[0]["threshold_m"] if rows else 0.005
    left.set_xlabel(f"fraction of probes moving the object > {1e3 * threshold:g} mm (d_p)")
    right.set_xlabel("RMS motion of the other probes (mm)")
    left.grid(axis="x", alpha=0.3)
    right.grid(axis="x", alpha=0.3)
    fig.suptitle("Do the probes bump the objects? (true poses before and after each goal / information probe)")
    fig.supxlabel(f"d_p: the paper's pose metric (1 cm ~ 0.1 rad); {_INTERVAL_TEXT}.", fontsize=7)
    fig.savefig(path)
    return path


def code_table(records) -> list[dict]:
    """Which code made the records: one row per (version, commit) with its number of records (records from
    before the stamp was recorded count as commit None)."""
    counts: dict[tuple, int] = {}
    for record in records:
        code = record.get("code") or {}
        key = (code.get("version"), code.get("commit"))
        counts[key] = counts.get(key, 0) + 1
    return [{"version": v, "commit": c, "records": n} for (v, c), n in counts.items()]


def _read_records(out_dir: Path):
    """(records, problems, from_table): the records of ``out_dir/results.jsonl``, else of its trial table."""
    read = read_results(results_path(out_dir))
    if read.records:
        return read.records, read.problems(), False
    table = out_dir / TABLE_NAME
    if table.is_file():
        return records_from_table(table), [], True
    raise FileNotFoundError(f"{results_path(out_dir)}: no trial records to draw (and no {TABLE_NAME} beside it)")


def _kept_tables(folder: Path) -> dict:
    """The tables a trial table cannot give, from the folder's existing ``summary.json`` (empty if none)."""
    try:
        old = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return {}
    return {key: old[key] for key in ("selection_time", "bumps", "code") if key in old}


def make_figures(out_dir, figures_dir=None, log=None) -> dict:
    """Draw every figure the records of ``out_dir/results.jsonl`` (or its ``trials.csv.gz``, module docstring)
    allow into ``figures_dir`` (default ``out_dir/figures``). Returns ``{"files": [paths], "tables": {...},
    "problems": [...], "folder": folder, "from_table": bool}``."""
    out_dir = Path(out_dir)
    records, problems, from_table = _read_records(out_dir)
    folder = Path(figures_dir) if figures_dir is not None else out_dir / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    success = success_table(records)
    for level in dict.fromkeys(r["uncertainty"] for r in success):
        files.append(success_chart([r for r in success if r["uncertainty"] == level], level,
                                   folder / f"success_{level}.png"))
    tradeoffs = {}
    for object_name, level in tradeoff_cells(records):
        rows = tradeoff_table(records, object_name, level)
        if rows:
            tradeoffs[f"{object_name}/{level}"] = rows
            files.append(tradeoff_chart(rows, object_name, level, folder / f"tradeoff_{object_name}_{level}.png"))
    fig6_object, fig6_level = FIG6_CELL.split("/")
    fig6_tests = check_tradeoff_claims(records, fig6_object, fig6_level)
    reliability = reliability_table(records)
    files.append(reliability_chart(reliability, folder / "reliability.png"))
    tables = {"interval": f"{int(CONFIDENCE * 100)}% two-sided {INTERVAL_METHOD}", "success": success,
              "tradeoff": tradeoffs, "reliability": reliability, "cap": cap_table(records),
              "fig6_tests": fig6_tests}
    if from_table:
        tables |= {"selection_time": [], "bumps": [], "code": code_table(records)} | _kept_tables(folder)
    else:
        timing = selection_time_table(records)
        files.append(selection_time_chart(timing, folder / "selection_time.png"))
        bumps = bump_table(records)
        files.append(bump_chart(bumps, folder / "bumps.png"))
        tables |= {"selection_time": timing, "bumps": bumps, "code": code_table(records)}
    atomic_write_text(folder / "summary.json", json.dumps(tables, indent=2, allow_nan=True) + "\n")
    atomic_write_text(folder / "summary.md", summary_markdown(tables))
    if not from_table:
        files.append(write_trial_table(records, folder / "trials.csv.gz"))
    return {"files": files, "tables": tables, "problems": problems, "folder": folder, "from_table": from_table}
