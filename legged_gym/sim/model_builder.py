"""Assemble the MuJoCo model: the Go2 plus the terrain box slots every world fills with its tile.

Each world carries only its own tile (per-world layout, see terrain/README.md): the model holds
`max_boxes` box geoms on the world body ("slots") that every world positions and sizes through
its batched geom fields, plus the border boxes that are the same for every tile.
"""

import os

import mujoco
import numpy as np

# The robot model: inside the package when installed from a wheel (setup.py copies resources/robots/
# there), else in the checkout's top-level resources/.
_INSTALLED_XML = os.path.join(os.path.dirname(__file__), "..", "resources", "robots", "go2", "go2.xml")
_CHECKOUT_XML = os.path.join(os.path.dirname(__file__), "..", "..", "resources", "robots", "go2", "go2.xml")
GO2_XML = os.path.normpath(_INSTALLED_XML if os.path.isfile(_INSTALLED_XML) else _CHECKOUT_XML)

TERRAIN_SLOT_PREFIX = "terrain_slot_"
TERRAIN_BORDER_PREFIX = "terrain_border_"
# Robot geoms use contype 2 / conaffinity 1, so terrain (1 / 2) touches the robot but not itself.
TERRAIN_CONTYPE = 1
TERRAIN_CONAFFINITY = 2
# Where unused slots wait: far below everything, too small to meet anything.
PARKED_POS = (0.0, 0.0, -100.0)
PARKED_HALF_SIZE = 0.01


def _add_box(spec: mujoco.MjSpec, name: str, box: np.ndarray, rgba) -> None:
    spec.worldbody.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=box[0:3].astype(float),
        size=box[3:6].astype(float),
        quat=box[6:10].astype(float),
        contype=TERRAIN_CONTYPE,
        conaffinity=TERRAIN_CONAFFINITY,
        friction=[1.0, 0.005, 0.0001],
        rgba=rgba,
        group=0,
    )


def parked_box() -> np.ndarray:
    return np.array([*PARKED_POS, *(3 * [PARKED_HALF_SIZE]), 1.0, 0.0, 0.0, 0.0], dtype=np.float32)


def build_spec(max_boxes: int, static_boxes: np.ndarray, robot_xml: str = GO2_XML) -> mujoco.MjSpec:
    """Robot + `max_boxes` parked terrain slots + the static border boxes."""
    spec = mujoco.MjSpec.from_file(os.path.abspath(robot_xml))
    for i in range(max_boxes):
        _add_box(spec, f"{TERRAIN_SLOT_PREFIX}{i}", parked_box(), [0.55, 0.55, 0.6, 1.0])
    for i, box in enumerate(static_boxes):
        _add_box(spec, f"{TERRAIN_BORDER_PREFIX}{i}", box, [0.45, 0.45, 0.5, 1.0])
    return spec


def geom_ids_with_prefix(mjm: mujoco.MjModel, prefix: str) -> np.ndarray:
    names = [mujoco.mj_id2name(mjm, mujoco.mjtObj.mjOBJ_GEOM, i) or "" for i in range(mjm.ngeom)]
    return np.array([i for i, n in enumerate(names) if n.startswith(prefix)], dtype=np.int64)
