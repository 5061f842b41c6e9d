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

from baselines.base import BaselinePolicy, make_policy, policy_class

#: The rival of each vehicle, ``"module:Class"`` (imported on first use).
RIVALS = {
    "Helicopter": "baselines.rivals.helicopter:HelicopterLQI",
    "Hexacopter": "baselines.rivals.hexacopter:HexacopterGeometric",
    "TiltQuad": "baselines.rivals.tiltquad:TiltQuadGeometricPID",
}


def rival_class(vehicle: str) -> type[BaselinePolicy]:
    """The rival policy class of a vehicle (``"Helicopter"``, ``"Hexacopter"`` or ``"TiltQuad"``)."""
    return policy_class(vehicle, RIVALS)


def make_rival(env: gym.Env, **kwargs: Any) -> BaselinePolicy:
    """The rival controller for ``env``'s vehicle, reading the env's parameters and observation layout."""
    return make_policy(env, RIVALS, "make_rival", **kwargs)
