"""``rwvtol/Helicopter-Hover-v0`` and ``rwvtol/Helicopter-Track-v0``: the single-main-rotor helicopter."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwvtol_gym.envs.core import InitialStateRanges, Limits, NominalState, Task, VehicleSpec
from rwvtol_gym.envs.docstrings import shared_sections
from rwvtol_gym.envs.rotorcraft_env import RotorcraftEnv
from rwvtol_gym.envs.vector import RotorcraftVectorEnv
from rwvtol_gym.tasks import Circle, Setpoint
from rwvtol_gym.vehicles import helicopter


def _rotor_hubs(state: np.ndarray, params: helicopter.Params) -> np.ndarray:
    return np.array(
        [
            [params.main_rotor_x, params.main_rotor_y, params.main_rotor_z],
            [params.tail_rotor_x, params.tail_rotor_y, params.tail_rotor_z],
        ]
    )


SPEC = VehicleSpec(
    name="Helicopter",
    module=helicopter,
    default_params="xcell60",
    command_names=helicopter.INPUT_NAMES,
    limits=Limits(tilt=np.deg2rad(80.0)),
    rotor_positions=_rotor_hubs,
)

# The Track reference: a horizontal circle of 2 m radius in 20 s (0.63 m/s, 0.2 m/s²), slow enough for the
# near-hover linear baseline; the report only regulates the helicopter.
CIRCLE_RADIUS = 2.0
CIRCLE_RATE = 2.0 * np.pi / 20.0


def hover_task(params: helicopter.Params) -> Task:
    """Reach and hold the origin at the trim attitude (the X-Cell hovers rolled ≈ 3°) from a random state."""
    R_trim = helicopter.hover_rotation(params)
    return Task(name="Hover", trajectory=Setpoint(rotation=R_trim), setpoint_rotation=R_trim)


def track_task(params: helicopter.Params) -> Task:
    """Follow a slow horizontal circle (documented in the env) at the trim attitude."""
    R_trim = helicopter.hover_rotation(params)
    return Task(
        name="Track",
        trajectory=Circle(CIRCLE_RADIUS, CIRCLE_RATE, rotation=R_trim),
        nominal=NominalState(velocity=(CIRCLE_RADIUS * CIRCLE_RATE, 0.0, 0.0)),
        ranges=InitialStateRanges(
            position=(0.3, 0.3, 0.3), velocity=(0.2, 0.2, 0.2), euler=(0.1, 0.1, 0.2), body_rates=(0.1, 0.1, 0.1)
        ),
    )


@shared_sections
class HelicopterEnv(RotorcraftEnv):
    """Single-main-rotor helicopter with a tail rotor (report §3.2; Mahony & Hamel model family).

    ## Description
    A conventional helicopter commanded through main-rotor thrust, the two flapping angles of the tip-path
    plane and the tail-rotor thrust. Dynamics: docs/physics.md §1 re-expressed in the z-up world / FLU body frame,
    with momentum drag, separate hub heights and the main-rotor reaction torque of the default ``xcell60``
    preset (X-Cell 60 SE, 8.2 kg), RK4 at ``physics_hz`` with the action held over each control period.

    ## Action Space
    ``Box(-1, 1, (4,), float32)``, mapped affinely to the physical inputs (``action_to_command``; inverse
    ``command_to_action``); out-of-range actions are clipped, non-finite actions raise ``ValueError``.

    | Num | Action                         | Min (-1)          | Max (+1)         | Unit |
    |-----|--------------------------------|-------------------|------------------|------|
    | 0   | main-rotor thrust T            | 0                 | 2 m g            | N    |
    | 1   | longitudinal flapping a        | −flapping_max     | flapping_max     | rad  |
    | 2   | lateral flapping b             | −flapping_max     | flapping_max     | rad  |
    | 3   | tail-rotor thrust T_t          | −tail_thrust_max  | tail_thrust_max  | N    |

    (``xcell60``: T ∈ [0, 160.9] N, a, b ∈ ±0.2 rad, T_t ∈ ±20 N.)

    ## Observation Space
    ``Box(float32)`` of named blocks (``observation_layout`` gives the slices; ``decode_observation``
    returns physical quantities), SI units, world frame unless stated:

    | Block            | Size | Content                                  | Unit   |
    |------------------|------|------------------------------------------|--------|
    | position_error   | 3    | x − x_d                                  | m      |
    | velocity_error   | 3    | ẋ − ẋ_d (world)                          | m/s    |
    | rotation         | 9    | R (body → world), row-major              | –      |
    | attitude_error   | 3    | e_R = ½ vee(RᵀR_d − R_dᵀR), body axes    | –      |
    | body_rates       | 3    | ω                                        | rad/s  |
    | ref_position     | 3    | x_d                                      | m      |
    | ref_velocity     | 3    | ẋ_d                                      | m/s    |
    | ref_acceleration | 3    | ẍ_d                                      | m/s²   |
    | ref_jerk         | 3    | x⃛_d                                      | m/s³   |
    | ref_rotation     | 9    | R_d, row-major                           | –      |
    | ref_body_rates   | 3    | ω_d                                      | rad/s  |

    ## Rewards
    {rewards}

    ## Starting State
    ``Hover``: at the origin ± U(1 m) per axis, velocity ± U(0.5 m/s), ZYX angles ± U(0.3, 0.3, 0.5 rad)
    about level, rates ± U(0.3 rad/s); the setpoint is the origin at the trim attitude (R_d = R_trim).
    ``Track``: at the origin moving at the circle's speed (0.63 m/s along x) ± U(0.3 m, 0.2 m/s, (0.1, 0.1,
    0.2) rad, 0.1 rad/s); the reference is ``x_d(t) = (2 sin Ωt, 2 (1 − cos Ωt), 0)`` m with Ω = 2π/20 rad/s
    at R_d = R_trim. ``reset(options={"initial_state": "nominal"})`` pins the nominal state (or pass a state).

    ## Episode End
    {episode_end}

    ## Disturbances
    {disturbances}
    Wind and gusts act through the helicopter's momentum drag −Q(v − w): an extra world force Q·w and its moment
    about the CoM.

    ## Arguments
    {arguments}

    ## Version History
    * v0: Initial version.

    Example:
        >>> import gymnasium as gym, rwvtol_gym
        >>> env = gym.make("rwvtol/Helicopter-Hover-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape
        (45,)
    """

    vehicle_spec = SPEC
    task_factories = {"Hover": hover_task, "Track": track_task}


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> RotorcraftVectorEnv:
    """The native VectorEnv of :class:`HelicopterEnv` (the ids' ``vector_entry_point``)."""
    return RotorcraftVectorEnv(HelicopterEnv, num_envs=num_envs, **kwargs)
