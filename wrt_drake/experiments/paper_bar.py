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

Fig. 6 (the drill at high uncertainty) is judged from the trade-off table, by the number of actions a
strategy needs to succeed 90 % of the time: the least average number of actions over the target successes
at which its measured success is at least 90 % (none if it never gets there).
"""

from __future__ import annotations

from dataclasses import dataclass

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


def actions_to_reach(rows: list[dict], strategy: str, success: float = 0.9) -> dict | None:
    """The cheapest cell of ``strategy`` in a trade-off table whose measured success is at least ``success``:
    the row with the least ``mean_actions`` among them, or None if no target got there."""
    reached = [r for r in rows if r["strategy"] == strategy and r["success_rate"] >= success]
    return min(reached, key=lambda r: r["mean_actions"]) if reached else None


def check_tradeoff_claims(rows: list[dict]) -> list[dict]:
    """Fig. 6's claims on one trade-off table (the drill at high uncertainty): depth 2 needs fewer actions
    than depth 1 to succeed 90 % of the time (the paper: about 4 against 7), and risk leaves do better than
    entropy leaves (at depth 1: fewer actions to 90 %, or 90 % reached at all). Each check: ``paper``,
    ``verdict`` (met / missed, or ``open`` when neither strategy reached 90 %), and the cells compared."""
    strategies = {r["strategy"] for r in rows}
    checks = []
    for paper, better, worse in (
            ("searching deeper reduces the number of actions needed to succeed more than 90 % of the time from "
             "an average of 7 actions to an average of 4", "rrg-info:2", "rrg-info:1"),
            ("risk leaves beat entropy leaves (RRG-Info against RRG-Info-Entropy, depth 1)", "rrg-info:1",
             "rrg-info-entropy:1")):
        if not {better, worse} <= strategies:
            continue
        a, b = actions_to_reach(rows, better), actions_to_reach(rows, worse)
        if a is None and b is None:
            result = "open"
        elif a is None:
            result = "missed"
        else:
            result = "met" if b is None or a["mean_actions"] < b["mean_actions"] else "missed"
        checks.append({"paper": paper, "better": better, "worse": worse, "verdict": result,
                       "better_cell": a, "worse_cell": b})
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


def tradeoff_markdown(name: str, rows: list[dict], claims: bool) -> list[str]:
    """A Fig. 6 table (strategy, target, success, mean actions) and, if ``claims``, the paper's Fig. 6 claims
    judged on it."""
    lines = [f"**trade-off, {name}** (per target success: success % [90 % Clopper-Pearson], mean actions, n)",
             "", "| strategy | target | success | mean actions | n |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['strategy']} | {_percent(r['target_success'])} | {_percent(r['success_rate'])} "
                     f"[{100 * r['lower']:.0f}, {100 * r['upper']:.0f}] | {r['mean_actions']:.1f} | {r['trials']} |")
    lines.append("")
    for check in check_tradeoff_claims(rows) if claims else []:
        def reach(cell):
            return "never reached 90 %" if cell is None else (
                f"{cell['mean_actions']:.1f} actions at target {_percent(cell['target_success'])}")
        lines.append(f"- \"{check['paper']}\": **{check['verdict']}**; {check['better']}: "
                     f"{reach(check['better_cell'])}, {check['worse']}: {reach(check['worse_cell'])}.")
    return lines + [""]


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
    for name, rows in tables.get("tradeoff", {}).items():
        if len({r["target_success"] for r in rows}) >= 2:      # a trade-off needs two targets at least
            lines += tradeoff_markdown(name, rows, claims=name == FIG6_CELL)
    return "\n".join(lines).rstrip() + "\n"
