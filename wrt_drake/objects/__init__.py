"""The object layer: YAML object specs, their solid geometry and their SDFormat models (no pydrake)."""

from wrt_drake.objects.geometry import BrokenMeshError, ObjectGeometry, build_geometry, object_geometry
from wrt_drake.objects.sdformat import object_sdf
from wrt_drake.objects.spec import (
    ObjectSpec,
    ObjectSpecError,
    UnknownObjectError,
    list_objects,
    load_object,
    object_dir,
)

__all__ = [
    "BrokenMeshError",
    "ObjectGeometry",
    "ObjectSpec",
    "ObjectSpecError",
    "UnknownObjectError",
    "build_geometry",
    "list_objects",
    "load_object",
    "object_dir",
    "object_geometry",
    "object_sdf",
]
