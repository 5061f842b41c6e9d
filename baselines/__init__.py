"""The report's classical controllers as policies with SB3's ``predict`` (built with ``from_env``).

=============  ============================================================  ===============================
Vehicle        Controller (report section)                                   Policy class
=============  ============================================================  ===============================
Helicopter     linear state feedback on the near-hover model (§4.2)          ``HelicopterStateFeedback``
Hexacopter     feedback linearisation of z and attitude (§4.1) + an outer    ``HexacopterFeedbackLinearization``
               position loop (an addition to the report, for x and y)
TiltQuad       dynamic feedback linearisation (§4.3)                         ``TiltQuadDFL``
=============  ============================================================  ===============================

Each ``baselines/<vehicle>.py`` holds that vehicle's controller only: gains, control law, policy class.
The reproduction of the report (closed-loop and open-loop runs from its initial conditions, figures, the
``python -m baselines.report`` command line) is the :mod:`baselines.report` package, which imports the
controllers; ``baselines.base`` holds the shared :class:`~baselines.base.BaselinePolicy` interface.
Classical rivals with integral action (LQI, geometric SE(3) with integral terms) are :mod:`baselines.rivals`,
built with ``make_rival`` / ``rival_class`` (re-exported here).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from baselines.base import BaselinePolicy, make_policy, policy_class
from baselines.rivals import make_rival, rival_class

__all__ = ["BaselinePolicy", "baseline_class", "make_baseline", "make_rival", "rival_class"]


#: The report's controller of each vehicle, ``"module:Class"`` (imported on first use).
REPORT_CONTROLLERS = {
    "Helicopter": "baselines.helicopter:HelicopterStateFeedback",
    "Hexacopter": "baselines.hexacopter:HexacopterFeedbackLinearization",
    "TiltQuad": "baselines.tiltquad:TiltQuadDFL",
}


def baseline_class(vehicle: str) -> type[BaselinePolicy]:
    """The baseline policy class of a vehicle (``"Helicopter"``, ``"Hexacopter"`` or ``"TiltQuad"``)."""
    return policy_class(vehicle, REPORT_CONTROLLERS)


def make_baseline(env: gym.Env, **kwargs: Any) -> BaselinePolicy:
    """The report's controller for ``env``'s vehicle, reading the env's parameters and observation layout."""
    return make_policy(env, REPORT_CONTROLLERS, "make_baseline", **kwargs)
