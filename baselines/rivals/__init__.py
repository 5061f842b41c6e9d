"""Fair classical rivals: what a practitioner would deploy instead of the report's laws, with integral action.

=============  ================================================================  ==========================
Vehicle        Controller                                                        Policy class
=============  ================================================================  ==========================
Helicopter     LQR with integral action (LQI) on the report's near-hover model   ``HelicopterLQI``
Hexacopter     geometric SE(3) tracking (Lee et al. 2010) + position integral    ``HexacopterGeometric``
TiltQuad       fully actuated geometric PID, static wrench allocation, tilt      ``TiltQuadGeometricPID``
               servo loops
=============  ================================================================  ==========================

Each flies every env of its vehicle through the same observation decoding and ``command_to_action`` as the
report's controllers (:class:`baselines.base.BaselinePolicy`); its integral state resets at ``episode_start``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from baselines.base import BaselinePolicy, _vehicle_name


def rival_class(vehicle: str) -> type[BaselinePolicy]:
    """The rival policy class of a vehicle (``"Helicopter"``, ``"Hexacopter"`` or ``"TiltQuad"``)."""
    if vehicle == "Helicopter":
        from baselines.rivals.helicopter import HelicopterLQI

        return HelicopterLQI
    if vehicle == "Hexacopter":
        from baselines.rivals.hexacopter import HexacopterGeometric

        return HexacopterGeometric
    if vehicle == "TiltQuad":
        from baselines.rivals.tiltquad import TiltQuadGeometricPID

        return TiltQuadGeometricPID
    raise ValueError(f"vehicle must be 'Helicopter', 'Hexacopter' or 'TiltQuad', got {vehicle!r}")


def make_rival(env: gym.Env, **kwargs: Any) -> BaselinePolicy:
    """The rival controller for ``env``'s vehicle, reading the env's parameters and observation layout."""
    name = _vehicle_name(env.unwrapped)
    if name is None:
        raise ValueError(f"make_rival needs an rwvtol env (single or vector), got {type(env.unwrapped).__name__}")
    return rival_class(name).from_env(env, **kwargs)
