"""The block library. Importing this package registers every block type."""

from blocks import (  # noqa: F401
    adaptive_ndof,
    channel,
    contact,
    conventional_controller,
    deadzone,
    discrete,
    force,
    impedance,
    linear,
    lti,
    lyapunov,
    master_controller,
    passivity,
    robot,
    slave_controller,
    sources,
    task_space,
    udp,
    urdf_robot,
    wave,
)
