"""The paper's results as checks on a campaign's tables, and the campaign's tables as Markdown.

Hsiao, Kaelbling and Lozano-Perez state their simulation results (section V) as claims about success rates
per object, each with the objects it exempts. :data:`SUCCESS_CLAIMS` holds them as data; each is judged per
object from the success table of :mod:`wrt_drake.experiments.stats` (``k`` successes in ``n`` trials, 90 %
Clopper-Pearson interval ``[lo, hi]``), for a claim that the rate is at least ``bar``:

* ``met``: ``k / n >= bar``;
* ``short``: ``k / n < bar <= hi``, the bar still inside the interval (more trials could settle it);
* ``missed``: ``hi < bar``, the bar above the whole interval;

and mirrored (``k / n <= bar``, ``lo <= bar``) for a claim that it is at most ``bar``. Words the paper gives
no number for are read as stated in each claim's ``reading`` (e.g. "seldom succeeds": at most 20 %).

Fig. 6 (the drill at high uncertainty) is judged on the trials' numbers of actions at equal target success:
:data:`TRADEOFF_CLAIMS` compares two strategies each by the stratified permutation test of
:mod:`wrt_drake.experiments.mean_test` (the mean over the targets of the difference of mean actions, its
two-sided p-value): "A needs fewer actions than B" is met when A's mean is lower with p < 0.05, missed when
B's is lower with p < 0.05, not shown otherwise; "A needs no fewer" is missed only when A's is lower with
p < 0.05. (Until issue 16 the claims were judged by one point per curve, the cheapest target reaching 90 %
success, which 40 trials per cell could not settle.)
"""

from __future__ import annotations

from dataclasses import dataclass

from wrt_drake.experiments.calibration import (CAP_GOAL_OVERALL, CAP_GOAL_PER_OBJECT, MIN_GRASPS, TOLERANCE,
                                               calibration_verdict, cap_verdicts)
from wrt_drake.experiments.mean_test import ALPHA, actions_by_target, fewer_verdict, stratified_permutation_test
from wrt_drake.planning.procedures import MAX_ACTIONS

VERDICTS = ("met", "short", "missed")
#: The trade-off the paper's Fig. 6 claims are about: the drill at high uncertainty.
FIG6_CELL = "power_drill/high"


@dataclass(frozen=True)
class SuccessClaim:
    """The paper claims that ``strategy`` at ``level`` succeeds at least (``above``) or at most ``bar`` for
    every object but ``exempt``."""

    paper: str
    level: str
    strategy: str
    bar: float
    above: bool = True
    exempt: tuple[str, ...] = ()
    reading: str = ""


SUCCESS_CLAIMS = (
    SuccessClaim("Using RRG-Goal allows us to succeed nearly all of the time", "low", "rrg-goal", 0.90,
                 reading="nearly all of the time: at least the 90 % target"),
    SuccessClaim("RRG-Info brings the success rate above 97 % for all objects except the tea box", "low",
                 "rrg-info:2", 0.97, exempt=("tea_box",)),
    SuccessClaim("executing the goal WRT open-loop seldom succeeds", "high", "open-loop", 0.20, above=False,
                 reading="seldom: at most 20 %"),
    SuccessClaim("Using just RRG-Goal is sufficient for all of the objects except the box [...] and the power "
                 "drill", "high", "rrg-goal", 0.90, exempt=("box", "power_drill"),
                 reading="sufficient: at least the 90 % target"),
    SuccessClaim("Using RRG-Info brings our success rate above 95 % for all objects except the cup and tea box",
                 "high", "rrg-info:2", 0.95, exempt=("cup", "tea_box")),
)


def verdict(row: dict, bar: float, above: bool = True) -> str:
    """``met``, ``short`` or ``missed`` for one success-table row (see the module docstring)."""
    rate = row["success_rate"]
    if above:
        return "met" if rate >= bar else ("short" if row["upper"] >= bar else "missed")
    return "met" if rate <= bar else ("short" if row["lower"] <= bar else "missed")


def check_success_claims(success_rows: list[dict], claims=SUCCESS_CLAIMS) -> list[dict]:
    """Judge each claim on every object the table has for its level and strategy: one dict per claim with
    ``claim``, ``objects`` (``object``, ``verdict``, ``success_rate``, ``lower``, ``upper``, ``trials``,
    ``gap`` = how far the rate is on the wrong side of the bar, 0 if on the right one), ``exempt`` (the
    exempted objects' rows) and a count per verdict. Claims the table has no rows for are left out."""
    checks = []
    for claim in claims:
        rows = [r for r in success_rows if r["uncertainty"] == claim.level and r["strategy"] == claim.strategy]
        if not rows:
            continue
        judged, exempt = [], []
        for row in rows:
            entry = {k: row[k] for k in ("object", "success_rate", "lower", "upper", "trials", "successes")}
            if row["object"] in claim.exempt:
                exempt.append(entry)
                continue
            side = claim.bar - row["success_rate"] if claim.above else row["success_rate"] - claim.bar
            judged.append(entry | {"verdict": verdict(row, claim.bar, claim.above), "gap": max(0.0, side)})
        counts = {v: sum(e["verdict"] == v for e in judged) for v in VERDICTS}
        checks.append({"claim": claim, "objects": judged, "exempt": exempt, "counts": counts})
    return checks


@dataclass(frozen=True)
class TradeoffClaim:
    """The paper claims that ``a`` needs fewer mean actions than ``b`` at equal target success (``fewer``), or
    no fewer (``fewer=False``)."""

    paper: str
    a: str
    b: str
    fewer: bool = True


TRADEOFF_CLAIMS = (
    TradeoffClaim("searching deeper reduces the number of actions needed to succeed more than 90 % of the time "
                  "from an average of 7 actions to an average of 4 (depth 2 against depth 1)", "rrg-info:2",
                  "rrg-info:1"),
    TradeoffClaim("searching to depth 3 yields no additional benefit (depth 3 against depth 2)", "rrg-info:3",
                  "rrg-info:2", fewer=False),
    TradeoffClaim("deeper search needs fewer actions (depth 3 against depth 1)", "rrg-info:3", "rrg-info:1"),
    TradeoffClaim("risk leaves beat entropy leaves (RRG-Info against RRG-Info-Entropy, depth 1)", "rrg-info:1",
                  "rrg-info-entropy:1"),
)


def check_tradeoff_claims(records, object_name: str = "power_drill", uncertainty: str = "high",
                          claims=TRADEOFF_CLAIMS) -> list[dict]:
    """Fig. 6's claims on the trials of one object and level (module docstring): per claim with trials of
    both strategies at a common target, ``paper``, ``a``, ``b``, ``fewer``, the test's ``difference`` (mean
    actions of a minus b, averaged over the common targets), ``p_value``, ``targets``, ``per_target``, and
    ``verdict``."""
    mine = [r for r in records if r["object"] == object_name and r["uncertainty"] == uncertainty]
    checks = []
    for claim in claims:
        a, b = actions_by_target(mine, claim.a), actions_by_target(mine, claim.b)
        if not set(a) & set(b):
            continue
        test = stratified_permutation_test(a, b)
        shown = fewer_verdict(test["difference"], test["p_value"])
        if claim.fewer:
            result = shown
        else:
            result = "missed" if shown == "met" else "met"
        checks.append({"paper": claim.paper, "a": claim.a, "b": claim.b, "fewer": claim.fewer, "verdict": result,
                       "alpha": ALPHA} | test)
    return checks


# ----------------------------------------------------------------------------------------------------- Markdown


def _percent(x: float) -> str:
    return f"{100 * x:.0f} %"


def _cell_text(row: dict) -> str:
    return (f"{_percent(row['success_rate'])} [{100 * row['lower']:.0f}, {100 * row['upper']:.0f}], "
            f"{row['mean_actions']:.1f}, n={row['trials']}")


def success_markdown(success_rows: list[dict]) -> list[str]:
    """Per level, a table of objects against strategies: success % [90 % interval], mean actions, n; and a
    row of totals."""
    lines = []
    for level in dict.fromkeys(r["uncertainty"] for r in success_rows):
        rows = [r for r in success_rows if r["uncertainty"] == level]
        strategies = list(dict.fromkeys(r["strategy"] for r in rows))
        lines += [f"**{level} uncertainty** (success % [90 % Clopper-Pearson], mean actions, n)", "",
                  "| object | " + " | ".join(strategies) + " |", "|---|" + "---|" * len(strategies)]
        for name in dict.fromkeys(r["object"] for r in rows):
            cells = {r["strategy"]: _cell_text(r) for r in rows if r["object"] == name}
            lines.append(f"| {name} | " + " | ".join(cells.get(s, "-") for s in strategies) + " |")
        totals = []
        for s in strategies:
            k = sum(r["successes"] for r in rows if r["strategy"] == s)
            n = sum(r["trials"] for r in rows if r["strategy"] == s)
            totals.append(f"{k}/{n} ({100 * k / max(n, 1):.1f} %)")
        lines += ["| **all** | " + " | ".join(totals) + " |", ""]
    return lines


def claims_markdown(checks: list[dict]) -> list[str]:
    """One line per claim: the paper's words, the counts per verdict, and every object not met with its
    rate, interval and gap."""
    lines = []
    for check in checks:
        claim = check["claim"]
        side = "at least" if claim.above else "at most"
        counts = ", ".join(f"{n} {v}" for v, n in check["counts"].items() if n)
        lines.append(f"- **{claim.level}, {claim.strategy}, {side} {_percent(claim.bar)}** (\"{claim.paper}\""
                     + (f"; {claim.reading}" if claim.reading else "") + f"): {counts}.")
        for entry in check["objects"]:
            if entry["verdict"] != "met":
                lines.append(f"  - {entry['object']}: {entry['verdict']}, {100 * entry['success_rate']:.1f} % "
                             f"[{100 * entry['lower']:.0f}, {100 * entry['upper']:.0f}] of {entry['trials']}, "
                             f"{100 * entry['gap']:.1f} points from the bar")
        if check["exempt"]:
            exempt = ", ".join(f"{e['object']} {_percent(e['success_rate'])}" for e in check["exempt"])
            lines.append(f"  - exempt: {exempt}")
    return lines


def tradeoff_markdown(name: str, rows: list[dict], checks=()) -> list[str]:
    """A Fig. 6 table (strategy, target, success, mean actions) and the paper's Fig. 6 claims judged by the
    permutation test (``checks`` of :func:`check_tradeoff_claims`)."""
    lines = [f"**trade-off, {name}** (per target success: success % [90 % Clopper-Pearson], mean actions, n)",
             "", "| strategy | target | success | mean actions | n |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['strategy']} | {_percent(r['target_success'])} | {_percent(r['success_rate'])} "
                     f"[{100 * r['lower']:.0f}, {100 * r['upper']:.0f}] | {r['mean_actions']:.1f} | {r['trials']} |")
    lines.append("")
    return lines + fig6_tests_markdown(checks) + [""]


def fig6_tests_markdown(checks) -> list[str]:
    """The paper's Fig. 6 claims judged by the permutation test (``checks`` of :func:`check_tradeoff_claims`)."""
    if not checks:
        return []
    first = checks[0]
    lines = [f"Fig. 6's claims, by a two-sided permutation test on mean actions at equal target (statistic: the "
             f"mean over the common targets of the difference of mean actions; {first['permutations']} "
             f"permutations within each target, seed {first['seed']}; alpha {first['alpha']}):", "",
             "| claim | A | B | targets | n A / n B | mean actions A - B | p | verdict |",
             "|---|---|---|---|---|---|---|---|"]
    for check in checks:
        targets = ", ".join(_percent(t) for t in check["targets"])
        relation = "fewer" if check["fewer"] else "no fewer"
        lines.append(f"| {check['paper']} (A: {relation}) | {check['a']} | {check['b']} | {targets} | "
                     f"{check['n_a']} / {check['n_b']} | {check['difference']:+.2f} | {check['p_value']:.4f} | "
                     f"**{check['verdict']}** |")
    return lines + [""]


def calibration_markdown(rows: list[dict]) -> list[str]:
    """The reliability table per robot (:func:`~wrt_drake.experiments.calibration.reliability_table`) and
    whether each bin passes issue 16's goal."""
    lines = []
    for robot, verdict_of in calibration_verdict(rows).items():
        mine = [r for r in rows if r["robot"] == robot]
        goal = {True: "**met**", False: "**missed**", None: "not judged (no bin has enough grasps)"}[verdict_of["met"]]
        worst = verdict_of["max_difference"]
        lines += [f"**Calibration, {robot}** ({verdict_of['grasps']} final grasps; predicted success = 1 - final "
                  f"risk; goal: in every bin with >= {MIN_GRASPS} grasps, measured within {100 * TOLERANCE:.0f} "
                  f"points of predicted): {goal}, {verdict_of['passed']} of {verdict_of['judged']} bins pass"
                  + (f", largest difference {100 * worst:.1f} points." if worst is not None else "."), "",
                  "| predicted | n | mean predicted | measured [90 % Clopper-Pearson] | difference | goal |",
                  "|---|---|---|---|---|---|"]
        for r in mine:
            passes = {True: "pass", False: "fail", None: f"n < {MIN_GRASPS}"}[r["passes"]]
            lines.append(f"| {r['bin_lo']:.1f}-{r['bin_hi']:.1f} | {r['grasps']} | {100 * r['mean_predicted']:.1f} % | "
                         f"{100 * r['measured']:.1f} % [{100 * r['lower']:.1f}, {100 * r['upper']:.1f}] | "
                         f"{100 * r['difference']:.1f} | {passes} |")
        lines.append("")
    return lines


def cap_markdown(rows: list[dict]) -> list[str]:
    """The cap report (:func:`~wrt_drake.experiments.calibration.cap_table`): per group of (robot, level, target)
    a table of objects against strategies, the percentage of episodes ending at the cap with the risk still
    >= delta; and issue 16's goals for RRG-Info."""
    lines = []
    keys = ("robot", "uncertainty", "target_success")
    for group in dict.fromkeys(tuple(r[k] for k in keys) for r in rows):
        mine = [r for r in rows if tuple(r[k] for k in keys) == group]
        strategies = list(dict.fromkeys(r["strategy"] for r in mine))
        robot, level, target = group
        lines += [f"**Episodes ending at the {MAX_ACTIONS}-action cap with the risk still >= delta**, {robot}, "
                  f"{level} uncertainty, target {_percent(target)} (at cap / episodes)", "",
                  "| object | " + " | ".join(strategies) + " |", "|---|" + "---|" * len(strategies)]
        for name in dict.fromkeys(r["object"] for r in mine):
            cells = {r["strategy"]: f"{100 * r['fraction']:.0f} % ({r['at_cap']}/{r['episodes']})"
                     for r in mine if r["object"] == name}
            label = "**all**" if name == "all" else name
            lines.append(f"| {label} | " + " | ".join(cells.get(s, "-") for s in strategies) + " |")
        lines.append("")
    for v in cap_verdicts(rows):
        lines.append(f"- {v['robot']}, {v['uncertainty']}, target {_percent(v['target_success'])}, {v['strategy']}: "
                     f"{100 * v['fraction']:.1f} % of {v['episodes']} at the cap (goal < {_percent(CAP_GOAL_OVERALL)}: "
                     f"**{'met' if v['overall_met'] else 'missed'}**); worst object {v['worst_object']} "
                     f"{100 * v['worst_fraction']:.0f} % (goal <= {_percent(CAP_GOAL_PER_OBJECT)}: "
                     f"**{'met' if v['per_object_met'] else 'missed'}**).")
    return lines + [""] if lines else []


def summary_markdown(tables: dict) -> str:
    """``summary.md``: the success tables, the paper's claims judged on them, and the trade-off tables."""
    lines = ["# Campaign summary", "", f"Intervals: {tables['interval']}.", ""]
    code = tables.get("code") or []
    if code:
        made = "; ".join(f"{row['records']} by {row['commit'] or 'an unrecorded commit'}" for row in code)
        lines += [f"Records: {made}.", ""]
    lines += success_markdown(tables["success"])
    checks = check_success_claims(tables["success"])
    if checks:
        lines += ["## Against the paper's claims", "",
                  "met: the rate is on the claimed side of the bar; short: it is not, but the 90 % interval "
                  "still reaches the bar; missed: the whole interval is on the wrong side.", ""]
        lines += claims_markdown(checks) + [""]
    if tables.get("reliability"):
        lines += ["## Calibration of the final grasps", ""] + calibration_markdown(tables["reliability"])
    if tables.get("cap"):
        lines += cap_markdown(tables["cap"])
    tested = False
    for name, rows in tables.get("tradeoff", {}).items():
        if len({r["target_success"] for r in rows}) >= 2:      # a trade-off needs two targets at least
            lines += tradeoff_markdown(name, rows, tables.get("fig6_tests", []) if name == FIG6_CELL else [])
            tested |= name == FIG6_CELL
    if not tested:
        lines += fig6_tests_markdown(tables.get("fig6_tests", []))
    return "\n".join(lines).rstrip() + "\n"
