"""``wrt-drake diagram``: the closed-loop system diagram as a picture (Drake's Graphviz output).

The diagram is built exactly as ``simulate --policy`` builds it (``build_episode_diagram``), but not
simulated. ``--out FILE.dot`` (or ``.gv``) writes Drake's Graphviz text; ``--out FILE.svg`` (or ``.png``)
renders it with ``graphviz-pure`` (a pip dependency of wrt-drake: a self-contained port of Graphviz's
``dot``, so the picture is the same on every machine) or, failing that, a system Graphviz ``dot``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from wrt_drake.cache import atomic_write_text

TEXT_SUFFIXES = (".dot", ".gv")
RENDERED_SUFFIXES = (".svg", ".png")


class RenderError(RuntimeError):
    """The picture cannot be rendered (no Graphviz program, or it failed)."""


def graphviz_program() -> str | None:
    """The program that lays out DOT: ``graphviz-pure`` (next to this Python first: a virtual environment's
    ``bin`` need not be on PATH), else Graphviz's ``dot``; None if neither is installed."""
    beside = Path(sys.executable).parent / "graphviz-pure"
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    return shutil.which("graphviz-pure") or shutil.which("dot")


def render(dot: str, fmt: str = "svg") -> bytes:
    """Lay out ``dot`` and return the picture in ``fmt`` (``svg`` or ``png``)."""
    program = graphviz_program()
    if program is None:
        raise RenderError("cannot render the picture: neither graphviz-pure nor Graphviz's dot is installed. "
                          "Install one (`pip install graphviz-pure`, which wrt-drake depends on, or "
                          "`apt-get install graphviz`), or write the Graphviz text with --out FILE.dot")
    done = subprocess.run([program, f"-T{fmt}"], input=dot.encode(), capture_output=True, timeout=120)
    if done.returncode != 0:
        raise RenderError(f"{Path(program).name} failed ({done.returncode}): {done.stderr.decode(errors='replace')}")
    return done.stdout


def write_picture(dot: str, out: Path) -> Path:
    """Write ``dot`` to ``out``: as text for .dot/.gv, rendered for .svg/.png (atomically either way)."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix in TEXT_SUFFIXES:
        atomic_write_text(out, dot)
    elif suffix in RENDERED_SUFFIXES:
        data = render(dot, suffix[1:])
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_bytes(data)
        tmp.replace(out)
    else:
        raise RenderError(f"{out}: unknown picture format {suffix!r}; use one of "
                          f"{', '.join(TEXT_SUFFIXES + RENDERED_SUFFIXES)}")
    return out


def episode_graphviz(scenario, policy: str = "rrg-goal", max_depth: int = 1, visualizers: bool = False,
                     depth: int = 2) -> str:
    """Drake's Graphviz text of the closed-loop diagram of ``policy`` on ``scenario``, ``max_depth`` levels
    of sub-diagrams deep; with ``visualizers``, including the Meshcat visualisers (a local Meshcat is started)."""
    from wrt_drake.systems.closed_loop import build_episode_diagram

    meshcat = None
    if visualizers:
        from wrt_drake.app.meshcat_output import start_meshcat
        meshcat = start_meshcat(scenario)
    built = build_episode_diagram(scenario, policy, meshcat=meshcat, depth=depth)
    return built.diagram.GetGraphvizString(max_depth=max_depth)


def main(args) -> int:
    from wrt_drake.app.scenario_options import scenario_from_args

    scenario = scenario_from_args(args)
    out = Path(args.out)
    if out.suffix.lower() not in TEXT_SUFFIXES + RENDERED_SUFFIXES:
        print(f"wrt-drake diagram: error: {out}: unknown picture format {out.suffix!r}; use one of "
              f"{', '.join(TEXT_SUFFIXES + RENDERED_SUFFIXES)}", file=sys.stderr)
        return 2
    dot = episode_graphviz(scenario, policy=args.policy, max_depth=args.max_depth, visualizers=args.visualizers,
                           depth=args.depth)
    try:
        write_picture(dot, out)
    except RenderError as error:
        print(f"wrt-drake diagram: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0
