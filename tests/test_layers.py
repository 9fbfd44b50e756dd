"""The science layers (geometry, belief, task, objects, robot description) never import pydrake."""

import subprocess
import sys

SCIENCE_MODULES = [
    "wrt_drake.poses", "wrt_drake.cache", "wrt_drake.scenario", "wrt_drake.typed_yaml",
    "wrt_drake.objects.spec", "wrt_drake.objects.geometry", "wrt_drake.objects.sdf",
    "wrt_drake.robot.barrett", "wrt_drake.robot.hand_layout", "wrt_drake.robot.generate_models",
    "wrt_drake.geometry.sdf", "wrt_drake.geometry.hand_points", "wrt_drake.geometry.penetration",
    "wrt_drake.geometry.swept_volume",
    "wrt_drake.task.wrt", "wrt_drake.task.observation", "wrt_drake.task.goal", "wrt_drake.task.library",
    "wrt_drake.task.paths", "wrt_drake.task.geometric_execution", "wrt_drake.task.execution_machine",
    "wrt_drake.belief.grid", "wrt_drake.belief.transition", "wrt_drake.belief.observation_model",
    "wrt_drake.belief.estimator",
]


def test_science_layers_do_not_import_pydrake():
    code = ("import sys\n" + "".join(f"import {m}\n" for m in SCIENCE_MODULES)
            + "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pydrake'))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", f"pydrake was imported: {out}"


def test_the_systems_layer_does_use_drake():
    out = subprocess.run([sys.executable, "-c", "import sys, wrt_drake.systems.station\n"
                          "print('pydrake' in sys.modules)"], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "True"
