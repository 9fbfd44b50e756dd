"""``wrt-drake objects``: the bundled objects, their size, mass and goal grasp."""

from __future__ import annotations

import json


from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import list_objects, load_object


def describe(name: str) -> dict:
    spec = load_object(name)
    geometry = object_geometry(spec)
    extent = geometry.bounds[1] - geometry.bounds[0]
    tolerance = spec.goal_grasp.tolerance
    return {"name": spec.name, "description": spec.description, "mass_kg": spec.mass_kg,
            "size_m": [round(float(v), 3) for v in extent], "symmetric": spec.rotational_symmetry,
            "symmetry_order": spec.symmetry_order, "pieces": len(spec.pieces),
            "goal_tolerance": {"x_m": tolerance.x_m, "y_m": tolerance.y_m,
                               "theta_deg": None if spec.rotational_symmetry else tolerance.theta_deg}}


def main(args) -> int:
    rows = [describe(name) for name in list_objects()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'object':<16}{'size x*y*z (cm)':<20}{'mass':>7}  {'goal tolerance':<26} description")
    for row in rows:
        size = " x ".join(f"{v * 100:.0f}" for v in row["size_m"])
        t = row["goal_tolerance"]
        theta = "any" if t["theta_deg"] is None else f"{t['theta_deg']:.0f} deg"
        if row["symmetry_order"] > 1:
            theta += f" mod {360 / row['symmetry_order']:g}"   # the goal repeats every 360/n deg
        tol = f"{t['x_m'] * 100:.1f}/{t['y_m'] * 100:.1f} cm, {theta}"
        summary = row["description"].split(":")[0].split(" (")[0].rstrip(".")
        print(f"{row['name']:<16}{size:<20}{row['mass_kg']:>5.2f}kg  {tol:<26} {summary}")
    return 0
