"""Where wrt-drake's bundled data lives: the ``models/`` and ``diagrams/`` folders, as package data.

Every caller that reads a bundled file (robot SDFormat models and ``package.xml``, object and WRT YAML
files, object meshes, scenario files) asks this module for the folder; nothing else computes a path from
``__file__``. This module imports only the standard library (it sits below every other layer).

How the data gets into the package
----------------------------------
The repository keeps ``models/`` and ``diagrams/`` at its top level. The package reaches them through two
relative symbolic links committed in git::

    wrt_drake/data/models   -> ../../models
    wrt_drake/data/diagrams -> ../../diagrams

and ``pyproject.toml`` declares everything under ``data/models`` and ``data/diagrams`` as package data of
``wrt_drake``. So one lookup, ``importlib.resources.files("wrt_drake") / "data" / NAME``, works in all
three ways the package is run:

* from a checkout (``PYTHONPATH=<repo>`` or the editable install ``pip install -e .``): the links lead to
  the top-level folders, so an edited model is seen at once;
* from a built wheel or ``pip install .``: setuptools follows the links when it copies package data, so the
  wheel holds real copies in ``site-packages/wrt_drake/data/`` and needs no checkout.

Why links rather than the alternatives: a setuptools ``package-dir`` mapping of ``models/`` into a
subpackage exists only for installed builds (a ``PYTHONPATH`` checkout would need a second, fallback lookup,
and an editable install one more import hook), and a build hook that copies the folders is code to keep
that the links make unnecessary. Links need a file system that has them; Drake's wheels exist only for
Linux and macOS, which do.

Paths are returned resolved, so in a checkout they are the top-level folders themselves (the same paths as
before this module existed: error messages, mesh URIs and Drake's package map are unchanged). Drake needs
real files, so the package must be installed unzipped (as pip always installs wheels).

``$WRT_DRAKE_MODELS``, when set, replaces the bundled ``models/`` folder for every caller (robot models,
objects, WRTs).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

PACKAGE = "wrt_drake"
DATA = "data"
MODELS_ENV = "WRT_DRAKE_MODELS"


class MissingDataError(FileNotFoundError):
    """A bundled data folder is not where the package expects it (a broken install, or a bad override)."""


def _package_dir() -> Path:
    """The folder of the imported ``wrt_drake`` package (as imported: not resolved)."""
    root = resources.files(PACKAGE)
    if not isinstance(root, Path):
        raise MissingDataError(f"the {PACKAGE} package is not on the file system ({root!r}); Drake needs its "
                               "model files as real files: install it unzipped (pip install)")
    return root


def bundled_dir(name: str) -> Path:
    """The resolved path of the bundled data folder ``name`` (``"models"`` or ``"diagrams"``).

    Raises MissingDataError if the folder is missing from the installed package."""
    path = (_package_dir() / DATA / name).resolve()
    if not path.is_dir():
        raise MissingDataError(f"wrt-drake's bundled {name}/ folder is missing: {path} (the package was built "
                               "without its data; reinstall it with pip install from the repository or a wheel)")
    return path


def models_dir() -> Path:
    """The ``models/`` folder: ``$WRT_DRAKE_MODELS`` if set, else the bundled one.

    Raises MissingDataError naming the variable if the override is not a folder."""
    override = os.environ.get(MODELS_ENV)
    if override:
        path = Path(override).expanduser().resolve()
        if not path.is_dir():
            raise MissingDataError(f"${MODELS_ENV}={override}: no such folder")
        return path
    return bundled_dir("models")


def diagrams_dir() -> Path:
    """The ``diagrams/`` folder of bundled scenario files."""
    return bundled_dir("diagrams")


def source_checkout() -> Path | None:
    """The repository root when the package runs from its source tree (a checkout on ``PYTHONPATH`` or an
    editable install), None when it runs from a built wheel or ``pip install .``.

    Told apart by the data links: they are symbolic links only in the source tree; a wheel holds copies."""
    package = _package_dir()
    if (package / DATA / "models").is_symlink():
        return package.resolve().parent
    return None
