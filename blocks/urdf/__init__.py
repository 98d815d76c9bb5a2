"""Robots from URDF files: the parsed model, its kinematics and dynamics, in traceable maths.

The API (each module's docstring gives the equations and units):

* :func:`load_model` (``blocks.urdf.model``): a URDF file as a :class:`RobotModel`
  (``bodies``: per moving joint its parent, origin, axis, spatial inertia, damping, friction,
  limits; ``frames``: every link's frame; ``joint_names``; ``n``), or a :class:`UrdfError`;
* ``blocks.urdf.dynamics``: :func:`rnea` (``M qdd + C qd + g``), :func:`rnea_reference`
  (``M qdd_r + C(q, qd) qd_r + g``, the Slotine-Li form), :func:`mass_matrix`,
  :func:`coriolis_matrix`, :func:`gravity_torque`, :func:`aba` (forward dynamics);
* ``blocks.urdf.kinematics``: :func:`frame_pose`, :func:`body_poses`, :func:`jacobian`;
* ``blocks.urdf.spatial``: the spatial algebra underneath (Featherstone's conventions).

All of it takes plain lists of floats (or traced symbols), so a block built on it runs in the
compiled engine's generated C. The block is ``blocks/urdf_robot.py`` (``type: urdf_robot``).
"""

from blocks.urdf.dynamics import (
    GRAVITY,
    aba,
    coriolis_matrix,
    gravity_torque,
    mass_matrix,
    rnea,
    rnea_reference,
)
from blocks.urdf.kinematics import body_poses, frame_pose, jacobian
from blocks.urdf.model import Body, RobotModel, load_model
from blocks.urdf.parse import UrdfError

__all__ = [
    "GRAVITY",
    "Body",
    "RobotModel",
    "UrdfError",
    "aba",
    "body_poses",
    "coriolis_matrix",
    "frame_pose",
    "gravity_torque",
    "jacobian",
    "load_model",
    "mass_matrix",
    "rnea",
    "rnea_reference",
]
