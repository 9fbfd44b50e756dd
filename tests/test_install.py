"""The bundled data (models/, diagrams/) reaches the code as package data, from a checkout and from a wheel.

The quick tests check :mod:`wrt_drake.resources` in this checkout. The slow one builds the wheel from a copy
of the checkout, installs it into a fresh virtual environment and runs the CLI from a folder outside the
checkout. The fresh environment takes its dependencies (drake, numpy, ...) from this interpreter's
site-packages through a ``.pth`` file and the wheel is installed with ``--no-deps``: a full install of the
dependencies costs about 2 minutes and 900 MB more and tests pip, not this package. A ``.pth`` entry is a
plain path, so the editable install of the checkout that this site-packages may hold (an import hook its own
``.pth`` file starts) stays inactive there; the test checks that ``wrt_drake`` and its data come from the
fresh environment all the same.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from wrt_drake import resources
from wrt_drake.app.common import DIAGRAMS_DIR
from wrt_drake.objects.spec import object_dir
from wrt_drake.robot.barrett import model_path, models_dir
from wrt_drake.task.wrt_library import wrt_dir

REPO = Path(__file__).resolve().parents[1]
VERSION = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
BUNDLED_OBJECTS = ["box", "brita_pitcher", "can", "cooler", "cup", "giant_tea_cup", "power_drill",
                   "spray_bottle", "tea_box", "toblerone"]


# ----------------------------------------------------------------------------------------------
# From this checkout.

def test_in_the_checkout_every_caller_finds_the_top_level_folders(monkeypatch):
    monkeypatch.delenv(resources.MODELS_ENV, raising=False)
    assert models_dir() == resources.models_dir() == REPO / "models"
    assert object_dir() == REPO / "models" / "objects"
    assert wrt_dir() == REPO / "models" / "wrts"
    assert DIAGRAMS_DIR == resources.diagrams_dir() == REPO / "diagrams"
    assert model_path("package.xml") == REPO / "models" / "package.xml"
    assert resources.source_checkout() == REPO


@pytest.mark.parametrize("name", ["models", "diagrams"])
def test_the_data_links_are_relative_so_any_clone_works(name):
    link = REPO / "wrt_drake" / "data" / name
    assert link.is_symlink()
    assert os.readlink(link) == f"../../{name}"


def test_the_models_override_applies_to_every_caller(tmp_path, monkeypatch):
    monkeypatch.setenv(resources.MODELS_ENV, str(tmp_path))
    assert models_dir() == tmp_path.resolve()
    assert object_dir() == tmp_path.resolve() / "objects"
    assert wrt_dir() == tmp_path.resolve() / "wrts"


def test_a_models_override_that_is_no_folder_is_refused_by_name(tmp_path, monkeypatch):
    missing = tmp_path / "nowhere"
    monkeypatch.setenv(resources.MODELS_ENV, str(missing))
    with pytest.raises(resources.MissingDataError, match=rf"\$WRT_DRAKE_MODELS={re.escape(str(missing))}: "
                                                           "no such folder"):
        object_dir()


def test_a_package_without_its_data_says_so(tmp_path, monkeypatch):
    monkeypatch.delenv(resources.MODELS_ENV, raising=False)
    monkeypatch.setattr(resources, "_package_dir", lambda: tmp_path)
    with pytest.raises(resources.MissingDataError, match="bundled diagrams/ folder is missing"):
        resources.diagrams_dir()
    with pytest.raises(resources.MissingDataError, match=re.escape(str(tmp_path / "data" / "models"))):
        models_dir()


def test_a_package_whose_data_are_copies_is_no_checkout(tmp_path, monkeypatch):
    (tmp_path / "data" / "models").mkdir(parents=True)
    monkeypatch.setattr(resources, "_package_dir", lambda: tmp_path)
    assert resources.source_checkout() is None


# ----------------------------------------------------------------------------------------------
# From a built wheel in a fresh virtual environment.

#: Run in the fresh environment: where the package and its data are, and Drake parses every model from there
#: (the robots through package://wrt_drake_models/..., every bundled object, the toblerone made from its mesh
#: file, whose convex pieces the SDFormat names in the cache).
PROBE = """
import json, sys
from pydrake.all import AddMultibodyPlantSceneGraph, DiagramBuilder
import wrt_drake
from wrt_drake import resources
from wrt_drake.experiments.trial import code_version
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.sdformat import object_sdf
from wrt_drake.objects.spec import list_objects, load_object
from wrt_drake.robot import drake_helpers

plant, _ = AddMultibodyPlantSceneGraph(DiagramBuilder(), 0.0)
parser = drake_helpers.make_parser(plant)
for name in ("bhand", "wam7", "hand_gantry"):
    drake_helpers.make_parser(plant, prefix=name).AddModels(url=f"package://wrt_drake_models/{name}.sdf")
sdf = {}
for name in list_objects():
    spec = load_object(name)
    sdf[name] = object_sdf(spec, object_geometry(spec))
    parser.AddModelsFromString(sdf[name], "sdf")
plant.Finalize()
print(json.dumps({
    "package": wrt_drake.__file__, "models": str(resources.models_dir()), "diagrams": str(resources.diagrams_dir()),
    "checkout": resources.source_checkout() and str(resources.source_checkout()), "code": code_version(),
    "package_map": parser.package_map().GetPath("wrt_drake_models"),
    "robot_bodies": [plant.HasBodyNamed(b) for b in ("bhand_palm", "wam_base", "gantry_end")],
    "objects": sorted(sdf), "instances": plant.num_model_instances(),
    "toblerone_mesh": [str(piece.file) for piece in load_object("toblerone").pieces if piece.kind == "mesh"],
    "paths": sys.path}))
"""


def _copy_of_the_checkout(destination: Path) -> Path:
    """The checkout's files without its local state (git, venvs, caches, earlier builds), links kept as links."""
    local = {"build", "dist", "runs", "out"}
    ignore_everywhere = shutil.ignore_patterns("__pycache__", "*.egg-info")

    def ignore(folder, names):
        skipped = set(ignore_everywhere(folder, names))
        if Path(folder) == REPO:
            skipped |= {n for n in names if n.startswith(".") or n in local}
        return skipped

    shutil.copytree(REPO, destination, symlinks=True, ignore=ignore)
    return destination


def _git_repository(folder: Path) -> None:
    """Make ``folder`` a git repository with one commit (a venv inside it must not report that commit)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "README").write_text("a checkout that is not wrt-drake's\n")
    for args in (["init", "-q"], ["add", "README"], ["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x"]):
        subprocess.run(["git", "-C", str(folder), *args], check=True, capture_output=True)


def _fresh_venv(folder: Path) -> Path:
    """A venv without pip whose site-packages also sees this interpreter's (the dependencies); its python."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True)
    python = folder / "bin" / "python"
    own = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         capture_output=True, text=True, check=True).stdout.strip()
    ours = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    (Path(own) / "_wrt_drake_test_deps.pth").write_text("".join(f"{p}\n" for p in ours))
    return python


def _run(args, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


@pytest.mark.slow
def test_the_wheel_works_outside_the_checkout(tmp_path):
    source = _copy_of_the_checkout(tmp_path / "src")
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", tmp_path / "wheels", source],
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stdout + built.stderr
    (wheel,) = (tmp_path / "wheels").glob("wrt_drake-*.whl")

    # Every data file of the checkout is in the wheel, under wrt_drake/data/.
    in_wheel = {n for n in zipfile.ZipFile(wheel).namelist() if n.startswith("wrt_drake/data/")}
    in_checkout = {f"wrt_drake/data/{p.relative_to(REPO).as_posix()}"
                   for folder in ("models", "diagrams") for p in (REPO / folder).rglob("*") if p.is_file()}
    assert in_checkout and in_wheel == in_checkout

    _git_repository(tmp_path)       # as a venv inside a checkout is: the records' commit must not be this one
    python = _fresh_venv(tmp_path / "venv")
    installed = subprocess.run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", wheel],
                               capture_output=True, text=True)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    shutil.rmtree(source)      # nothing may lean on the copy it was built from

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", resources.MODELS_ENV)}
    site_packages = (tmp_path / "venv" / "lib").resolve()
    wrt_drake_cli = tmp_path / "venv" / "bin" / "wrt-drake"

    probe = _run([python, "-c", PROBE], elsewhere, env)
    assert probe.returncode == 0, probe.stderr
    found = json.loads(probe.stdout.strip().splitlines()[-1])
    package = Path(found["package"]).resolve()
    assert site_packages in package.parents and package.parent.name == "wrt_drake"
    data = package.parent / "data"
    assert Path(found["models"]) == Path(found["package_map"]) == data / "models"
    assert Path(found["diagrams"]) == data / "diagrams"
    assert found["checkout"] is None and found["code"] == {"version": VERSION, "commit": None}
    assert found["robot_bodies"] == [True, True, True]
    assert found["objects"] == BUNDLED_OBJECTS and found["instances"] == 2 + 3 + len(BUNDLED_OBJECTS)
    assert found["toblerone_mesh"] == [str(data / "models" / "objects" / "meshes" / "triangular_prism.obj")]
    assert not [p for p in found["paths"] if p and Path(p).resolve() in (REPO, REPO / "wrt_drake")]

    objects = _run([wrt_drake_cli, "objects"], elsewhere, env)
    assert objects.returncode == 0, objects.stderr
    listed = [line.split()[0] for line in objects.stdout.splitlines()[1:] if line.strip()]
    assert listed == BUNDLED_OBJECTS

    episode = _run([wrt_drake_cli, "simulate", "--object", "can", "--policy", "open-loop"], elsewhere, env)
    assert episode.returncode == 0, episode.stdout + episode.stderr
    lines = episode.stdout.strip().splitlines()
    assert lines[0] == "open-loop: 1 action(s), grasped"
    assert any(line.startswith("SUCCESS: final grasp on the can with the floating robot") for line in lines)
    assert re.fullmatch(r"\s*\d+\.\d\d s simulated in \d+\.\d\d s wall time", lines[-1])
