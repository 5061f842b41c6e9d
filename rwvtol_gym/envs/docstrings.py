"""The docstring sections the three vehicle envs share, written once and filled in with each vehicle's numbers.

A vehicle env's class docstring keeps what is its own: Description, Action Space, Observation Space, Starting
State, what its disturbances act through, Version History and the example. Under the headings of the sections
they share it has a placeholder line (``{rewards}``, ``{episode_end}``, ``{disturbances}``, ``{arguments}``),
which the class decorator :func:`shared_sections` replaces with the text below. The numbers in that text are
read from the code (the class's :class:`~rwvtol_gym.envs.core.VehicleSpec` limits and default preset, the
:class:`~rwvtol_gym.envs.core.RewardWeights` defaults, the constructor's defaults, the registered episode
length), so ``help(env)`` shows the whole docstring and it cannot drift from what the env does.
"""

from __future__ import annotations

import inspect
import textwrap
from typing import Any, TypeVar

import numpy as np

from rwvtol_gym import EPISODE_STEPS
from rwvtol_gym.envs.core import RewardWeights, VehicleSpec

T = TypeVar("T", bound=type)

# (symbol, RewardWeights field, unit) in the order of the formula.
_WEIGHTS = (
    ("w_p", "position", "1/m"),
    ("w_R", "attitude", "1/rad"),
    ("w_v", "velocity", "s/m"),
    ("w_ω", "rates", "s/rad"),
    ("w_u", "effort", "–"),
    ("w_Δ", "smoothness", "–"),
    ("w_term", "termination", "–"),
    ("β", "precision", "–"),
    ("k", "precision_scale", "–"),
    ("w_α", "tilt", "–"),
)

REWARDS = """\
``r = exp(−c) − w_u·mean((a − a_trim)²) − w_Δ·mean((a − a_prev)²) − w_term·[terminated]`` with
``c = w_p‖e_p‖ + w_R θ + w_v‖e_v‖ + w_ω‖ω − ω_d‖``, θ the geodesic angle between R and R_d. With
``precision`` β > 0 the tracking term exp(−c) becomes (1 − β)·exp(−c) + β·exp(−k·c), whose narrow kernel
separates centimetres. On a vehicle with tilting rotors, ``tilt`` w_α > 0 adds −w_α·mean((α/α_max)²), α the
tilt angles and α_max the tilt stop (``reward_tilt`` in ``info``; any other vehicle raises ``ValueError``).
The tracking term is 0 on the terminating step. The weights are the fields of
``reward_weights`` (:class:`~rwvtol_gym.envs.core.RewardWeights`, or a dict of overrides):

{weights}

``info`` contains the individual reward terms (``reward_tracking``, ``reward_effort``, ``reward_smoothness``,
``reward_termination``, and ``reward_tilt`` where w_α > 0, which sum to the reward) and the errors
(``position_error``, ``attitude_error``, ``velocity_error``, ``rate_error``)."""

EPISODE_END = """\
Termination (reason in ``info["termination_reason"]``): non-finite state, more than {position_error:g} m from the
reference, {tilt}speed above {speed:g} m/s or body rates above {body_rates:g} rad/s. Truncation: {steps} steps
({seconds:g} s at the default control rate) through ``register(max_episode_steps=...)``."""

DISTURBANCES = """\
Off by default (all-off options run the nominal code, bit for bit). ``disturbances=`` takes a
:class:`rwvtol_gym.disturbances.Disturbances`, a dict of its fields, or a condition name (``"nominal"``,
``"wind"``, ``"gusts"``, ``"mismatch"``, ``"noise"``, ``"lag"``): constant wind plus Dryden gusts (acting
through the vehicle's drag, below); random force/torque impulses; per-episode randomisation of mass, inertia,
thrust/drag coefficients and arm length (``env.params`` stays nominal, the physics runs the randomised ones:
``true_params`` in the reset info); Gaussian sensor noise and an observation delay; a first-order actuator lag
on the physical command. Everything is drawn from the episode's seed; with wind, ``info["wind"]`` is the wind
vector (m/s). Models and numbers: :mod:`rwvtol_gym.disturbances`."""


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    """A Markdown table with its columns padded to a common width (readable as plain text in ``help()``)."""
    widths = [max(len(r[j]) for r in (header, *rows)) for j in range(len(header))]

    def line(cells: tuple[str, ...]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return "\n".join([line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(line, rows)])


def rewards() -> str:
    """The Rewards section, with the :class:`RewardWeights` defaults."""
    defaults = RewardWeights()
    rows = [(sym, f"``{name}``", f"{getattr(defaults, name):g}", unit) for sym, name, unit in _WEIGHTS]
    return REWARDS.format(weights=_table(("Symbol", "Field", "Default", "Unit"), rows))


def episode_end(spec: VehicleSpec, control_hz: float) -> str:
    """The Episode End section, with the vehicle's termination limits and the registered episode length."""
    lim = spec.limits
    tilt = "" if lim.tilt is None else f"tilt beyond {np.rad2deg(lim.tilt):g}°, "
    return EPISODE_END.format(
        position_error=lim.position_error,
        tilt=tilt,
        speed=lim.speed,
        body_rates=lim.body_rates,
        steps=EPISODE_STEPS,
        seconds=EPISODE_STEPS / control_hz,
    )


def arguments(spec: VehicleSpec, defaults: dict[str, Any]) -> str:
    """The Arguments table, with the vehicle's presets and the constructor's defaults."""
    presets = ", ".join(f'"{name}"' for name in sorted(spec.module.PRESETS))
    rows = [
        ("task", "str", '"Hover"', '"Hover" or "Track" (set by the registered id)'),
        ("params", "str or Params", f'"{spec.default_params}"', f"preset name ({presets}) or Params"),
        ("control_hz", "float", f"{defaults['control_hz']:g}", "action rate (Hz)"),
        ("physics_hz", "float", f"{defaults['physics_hz']:g}", "RK4 rate (Hz), multiple of control_hz"),
        ("reward_weights", "RewardWeights/dict", "defaults", "reward weights (see Rewards)"),
        ("render_mode", "str or None", "None", '"rgb_array" or "human"'),
        ("disturbances", "see Disturbances", "None (off)", "disturbance / mismatch options"),
        ("integral_observation", "bool", "False", "append ∫ position error dt (3, m·s) to the obs"),
        ("position_error_limit", "float or None", "None", "append the position error saturated at this norm (3, m)"),
        ("attitude_error_limit", "float or None", "None", "append the attitude error saturated at this norm (3, rad)"),
    ]
    if spec.action_interfaces:
        names = ", ".join(f'"{name}"' for name in ("vehicle", *spec.action_interfaces))
        rows += [
            ("action_interface", "str", '"vehicle"', f"{names}: actuator actions, or see Action Space"),
            ("observation_frame", "str", '"world"', '"world" or "setpoint" (needs an action_interface)'),
        ]
    return _table(("Parameter", "Type", "Default", "Description"), rows)


def shared_sections(cls: T) -> T:
    """Class decorator: fill the shared sections' placeholder lines of a vehicle env's docstring.

    Raises:
        ValueError: If a placeholder is missing or repeated (a section would be lost or doubled), or the
            docstring has a placeholder this module does not know.
    """
    if cls.__doc__ is None:  # python -OO strips docstrings
        return cls
    defaults = {
        name: p.default for name, p in inspect.signature(cls.__init__).parameters.items() if p.default is not p.empty
    }
    spec = cls.vehicle_spec
    sections = {
        "rewards": rewards(),
        "episode_end": episode_end(spec, defaults["control_hz"]),
        "disturbances": DISTURBANCES,
        "arguments": arguments(spec, defaults),
    }
    lines = cls.__doc__.split("\n")
    for name, text in sections.items():
        at = [i for i, line in enumerate(lines) if line.strip() == f"{{{name}}}"]
        if len(at) != 1:
            raise ValueError(f"{cls.__name__}: the docstring needs one line '{{{name}}}', found {len(at)}")
        indent = lines[at[0]][: len(lines[at[0]]) - len(lines[at[0]].lstrip())]
        lines[at[0]] = textwrap.indent(text, indent, lambda line: bool(line.strip()))
    doc = "\n".join(lines)
    leftover = [line.strip() for line in doc.split("\n") if line.strip().startswith("{") and line.strip().endswith("}")]
    if leftover:
        raise ValueError(f"{cls.__name__}: unknown docstring placeholder(s) {leftover}")
    cls.__doc__ = doc
    return cls
