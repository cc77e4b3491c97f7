"""The vehicle models of uav-dynamics: ``state`` as a float64 NumPy array,
``derivative(x, u)`` and ``step(u, dt)``.

- :class:`Quadrotor`: the 6-DOF quadrotor with first-order motors (16 states: position NED
  m, attitude rad, body velocity m/s, body rates rad/s, rotor speeds RPM; 4 rotor speed
  commands, RPM), stepped by RK4.
- :func:`FixedWingLateral`, :func:`FixedWingLon`, :func:`FixedWingLat`: the linear fixed-wing
  models of sections 4.1 and 5 (``A`` and ``B`` as arrays), stepped exactly (zero-order hold).
- :class:`Follower`: a formation follower's point-mass kinematics (6 states, 3 body
  accelerations), stepped by RK4.
"""

from __future__ import annotations

import json
from typing import Any

from ._uav import Follower as _Follower
from ._uav import LinearModelCore as LinearModel
from ._uav import Quadrotor as _Quadrotor

__all__ = ["Quadrotor", "Follower", "LinearModel", "FixedWingLateral", "FixedWingLon", "FixedWingLat"]


def Quadrotor(ground: bool = False, **params: Any) -> _Quadrotor:
    """A quadrotor with ``QuadrotorParams`` keys as keywords (``mass_kg=1.2``), at rest at the
    origin with the rotors at hover speed. ``ground=True`` makes the plane z = 0 solid."""
    return _Quadrotor(json.dumps(params), ground)


def Follower(**config: Any) -> _Follower:
    """A formation follower with ``FollowerConfig`` keys as keywords."""
    return _Follower(json.dumps(config))


def FixedWingLateral() -> LinearModel:
    """The path-following lateral model (eqs. 4.18-4.21): x = [beta, p, r, psi], u = [rudder, aileron] (rad)."""
    return LinearModel("fixed_wing_lateral")


def FixedWingLon() -> LinearModel:
    """The longitudinal model (eq. 5.32): x = [du, w, q, theta, dz], u = [elevator, throttle]."""
    return LinearModel("fixed_wing_lon")


def FixedWingLat() -> LinearModel:
    """The lateral model (eq. 5.36): x = [v, p, r, phi, psi], u = [aileron, rudder]."""
    return LinearModel("fixed_wing_lat")
