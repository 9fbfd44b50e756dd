"""SDFormat 1.9 text for an object, for Drake's parser (plain text: this module does not import pydrake).

The model is named after the object and has one link ``object`` whose body frame is O (origin on the
table surface below the object). It carries the inertial from :class:`ObjectGeometry`, one collision
per convex shape -- primitives as ``<box>``, ``<cylinder>``, ``<sphere>``, ``<capsule>``; convex mesh
parts as ``<mesh>`` with ``<drake:declare_convex/>`` -- each with Coulomb friction and compliant
hydroelastic properties, and one visual per piece.
"""

from __future__ import annotations

from xml.sax.saxutils import escape

import numpy as np

from wrt_drake.contact_properties import HUNT_CROSSLEY_DISSIPATION_S_PER_M, POINT_CONTACT_STIFFNESS_N_PER_M
from wrt_drake.objects.geometry import ObjectGeometry, Shape
from wrt_drake import poses
from wrt_drake.objects.spec import ObjectSpec

VISUAL_RGBA = (0.75, 0.45, 0.2, 1.0)


def _num(x: float) -> str:
    x = float(x)
    return "0" if abs(x) < 1e-12 else f"{x:.9g}"


def _pose(X: np.ndarray) -> str:
    rpy = poses.rpy_from_rotation(X[:3, :3])
    return " ".join(_num(v) for v in (*X[:3, 3], *rpy))


def _geometry_xml(shape: Shape) -> str:
    """The ``<geometry>`` body for one shape."""
    if shape.kind == "box":
        return f"<box><size>{' '.join(_num(v) for v in shape.size_m)}</size></box>"
    if shape.kind == "sphere":
        return f"<sphere><radius>{_num(shape.radius_m)}</radius></sphere>"
    if shape.kind in ("cylinder", "capsule"):
        return (f"<{shape.kind}><radius>{_num(shape.radius_m)}</radius>"
                f"<length>{_num(shape.length_m)}</length></{shape.kind}>")
    convex = "<drake:declare_convex/>" if shape.convex else ""
    return f"<mesh><uri>{escape(shape.file.resolve().as_uri())}</uri>{convex}</mesh>"


def resolution_hint_m(shape: Shape) -> float | None:
    """Target tetrahedron edge length for Drake's compliant mesh of a curved shape (None if flat)."""
    if shape.kind in ("sphere", "cylinder", "capsule"):
        return max(0.5 * shape.radius_m, 0.001)
    return None


def _proximity_xml(spec: ObjectSpec, shape: Shape) -> str:
    hint = resolution_hint_m(shape)
    lines = [
        "<drake:proximity_properties>",
        "  <drake:compliant_hydroelastic/>",
        f"  <drake:hydroelastic_modulus>{_num(spec.hydroelastic_modulus_pa)}</drake:hydroelastic_modulus>",
        *([f"  <drake:mesh_resolution_hint>{_num(hint)}</drake:mesh_resolution_hint>"] if hint else []),
        f"  <drake:point_contact_stiffness>{_num(POINT_CONTACT_STIFFNESS_N_PER_M)}</drake:point_contact_stiffness>",
        f"  <drake:hunt_crossley_dissipation>{_num(HUNT_CROSSLEY_DISSIPATION_S_PER_M)}"
        "</drake:hunt_crossley_dissipation>",
        f"  <drake:mu_dynamic>{_num(spec.friction)}</drake:mu_dynamic>",
        f"  <drake:mu_static>{_num(spec.friction)}</drake:mu_static>",
        "</drake:proximity_properties>",
    ]
    return "\n".join("        " + line for line in lines)


def _inertial_xml(geometry: ObjectGeometry) -> str:
    i = geometry.inertia
    com = geometry.center_of_mass
    return (
        "      <inertial>\n"
        f"        <pose>{_num(com[0])} {_num(com[1])} {_num(com[2])} 0 0 0</pose>\n"
        f"        <mass>{_num(geometry.mass_kg)}</mass>\n"
        "        <inertia>"
        f"<ixx>{_num(i[0, 0])}</ixx><ixy>{_num(i[0, 1])}</ixy><ixz>{_num(i[0, 2])}</ixz>"
        f"<iyy>{_num(i[1, 1])}</iyy><iyz>{_num(i[1, 2])}</iyz><izz>{_num(i[2, 2])}</izz>"
        "</inertia>\n"
        "      </inertial>"
    )


def object_sdf(spec: ObjectSpec, geometry: ObjectGeometry) -> str:
    """The SDFormat 1.9 model of ``spec`` (see the module docstring)."""
    parts = [
        '<?xml version="1.0"?>',
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">',
        f'  <model name="{escape(spec.name)}">',
        '    <link name="object">',
        _inertial_xml(geometry),
    ]
    for k, shape in enumerate(geometry.collision):
        parts += [
            f'      <collision name="collision_{k}_{escape(shape.name)}">',
            f"        <pose>{_pose(shape.X_OS)}</pose>",
            f"        <geometry>{_geometry_xml(shape)}</geometry>",
            _proximity_xml(spec, shape),
            "      </collision>",
        ]
    rgba = " ".join(_num(v) for v in VISUAL_RGBA)
    for k, shape in enumerate(geometry.visual):
        parts += [
            f'      <visual name="visual_{k}_{escape(shape.name)}">',
            f"        <pose>{_pose(shape.X_OS)}</pose>",
            f"        <geometry>{_geometry_xml(shape)}</geometry>",
            f"        <material><diffuse>{rgba}</diffuse></material>",
            "      </visual>",
        ]
    parts += ["    </link>", "  </model>", "</sdf>", ""]
    return "\n".join(parts)
