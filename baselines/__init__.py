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

from baselines.base import BaselinePolicy, _vehicle_name
from baselines.rivals import make_rival, rival_class

__all__ = ["BaselinePolicy", "baseline_class", "make_baseline", "make_rival", "rival_class"]


def baseline_class(vehicle: str) -> type[BaselinePolicy]:
    """The baseline policy class of a vehicle (``"Helicopter"``, ``"Hexacopter"`` or ``"TiltQuad"``)."""
    if vehicle == "Helicopter":
        from baselines.helicopter import HelicopterStateFeedback

        return HelicopterStateFeedback
    if vehicle == "Hexacopter":
        from baselines.hexacopter import HexacopterFeedbackLinearization

        return HexacopterFeedbackLinearization
    if vehicle == "TiltQuad":
        from baselines.tiltquad import TiltQuadDFL

        return TiltQuadDFL
    raise ValueError(f"vehicle must be 'Helicopter', 'Hexacopter' or 'TiltQuad', got {vehicle!r}")


def make_baseline(env: gym.Env, **kwargs: Any) -> BaselinePolicy:
    """The report's controller for ``env``'s vehicle, reading the env's parameters and observation layout."""
    name = _vehicle_name(env.unwrapped)
    if name is None:
        raise ValueError(f"make_baseline needs an rwvtol env (single or vector), got {type(env.unwrapped).__name__}")
    return baseline_class(name).from_env(env, **kwargs)
