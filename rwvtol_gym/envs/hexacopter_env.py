"""``rwvtol/Hexacopter-Hover-v1`` and ``rwvtol/Hexacopter-Track-v1``: the six-rotor hexacopter."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwvtol_gym.envs.core import InitialStateRanges, Limits, NominalState, Task, VehicleSpec
from rwvtol_gym.envs.docstrings import shared_sections
from rwvtol_gym.envs.rotorcraft_env import RotorcraftEnv
from rwvtol_gym.envs.vector import RotorcraftVectorEnv
from rwvtol_gym.tasks import Setpoint, Sinusoid
from rwvtol_gym.vehicles import hexacopter


def _rotor_speed_block(state: np.ndarray, params: hexacopter.Params) -> np.ndarray:
    # The actual rotor speeds are states only with motor lag; without it the block is empty.
    return np.asarray(state)[..., hexacopter.STATE_SIZE :]


def _command_bounds(params: hexacopter.Params) -> tuple[np.ndarray, np.ndarray]:
    # Rotor speeds symmetric about hover, as wide as the motor allows: action 0 is the hover trim, so an
    # untrained policy starts near hover instead of at 61 % of the hover thrust (the middle of [0, ω_max]).
    # The lower end is a realistic idle speed: ESCs keep rotors spinning in flight.
    w_h = float(hexacopter.hover_rotor_speed(params)[0])
    half = min(w_h, params.max_rotor_speed - w_h)
    return np.full(6, w_h - half), np.full(6, w_h + half)


SPEC = VehicleSpec(
    name="Hexacopter",
    module=hexacopter,
    default_params="firefly",
    command_names=hexacopter.COMMAND_NAMES,
    extras={"rotor_speeds": (_rotor_speed_block, 2000.0)},
    limits=Limits(tilt=np.deg2rad(80.0)),
    rotor_positions=lambda state, params: hexacopter.rotor_positions(params),
    command_bounds=_command_bounds,
)


def hover_task(params: hexacopter.Params) -> Task:
    """Reach and hold the origin, level, from a random initial state."""
    return Task(name="Hover", trajectory=Setpoint())


def track_task(params: hexacopter.Params) -> Task:
    """The report's task (§4.1): z_d = cos t (x_d = y_d = 0), level attitude, from z0 = 1, η0 = (0.5, 0.5, 0.5)."""
    return Task(
        name="Track",
        trajectory=Sinusoid(amplitude=(0.0, 0.0, 1.0), frequency=(0.0, 0.0, 1.0), name="report: z_d = cos t"),
        nominal=NominalState(position=(0.0, 0.0, 1.0), euler=(0.5, 0.5, 0.5)),
        ranges=InitialStateRanges(
            position=(0.2, 0.2, 0.2), velocity=(0.2, 0.2, 0.2), euler=(0.1, 0.1, 0.1), body_rates=(0.1, 0.1, 0.1)
        ),
    )


@shared_sections
class HexacopterEnv(RotorcraftEnv):
    """Hexacopter driven by its six rotor speeds (report §3.3; Alaimo et al. 2013).

    ## Description
    A flat hexacopter with three counter-rotating rotor pairs. Dynamics: docs/physics.md §2 (quaternion attitude,
    allocation derived from the rotor geometry, rotor gyroscopic torque, first-order motor lag in the default
    ``firefly`` preset), RK4 at ``physics_hz`` with the action held over each control period. Default
    airframe: the AscTec Firefly of RotorS (1.5 kg, motor time constant 25 ms).

    ## Action Space
    ``Box(-1, 1, (6,), float32)``, mapped affinely to commanded rotor speeds (``action_to_command``; inverse
    ``command_to_action``); out-of-range actions are clipped, non-finite actions raise ``ValueError``.

    | Num | Action                           | Min (-1)  | Max (+1)   | Unit  |
    |-----|----------------------------------|-----------|------------|-------|
    | 0-5 | rotor speed ω_1..ω_6 (commanded) | ω_h − Δ   | ω_h + Δ    | rad/s |

    The range is symmetric about the hover speed ω_h, Δ = min(ω_h, ω_max − ω_h), so action 0 is hover
    (``firefly``: ω_h ≈ 535 rad/s, range [232, 838] rad/s, thrust 19 %–245 % of hover per rotor;
    ``report``: [13, 1000] rad/s).

    ## Observation Space
    ``Box(float32)`` of named blocks (``observation_layout`` gives the slices; ``decode_observation``
    returns physical quantities), SI units, world frame unless stated:

    | Block            | Size  | Content                                  | Unit   |
    |------------------|-------|------------------------------------------|--------|
    | position_error   | 3     | ξ − ξ_d                                  | m      |
    | velocity_error   | 3     | ξ̇ − ξ̇_d                                  | m/s    |
    | rotation         | 9     | R(q) (body → world), row-major           | –      |
    | attitude_error   | 3     | e_R = ½ vee(RᵀR_d − R_dᵀR), body axes    | –      |
    | body_rates       | 3     | ν = (p, q, r)                            | rad/s  |
    | rotor_speeds     | 6 / 0 | actual rotor speeds (with motor lag only) | rad/s  |
    | ref_position     | 3     | ξ_d                                      | m      |
    | ref_velocity     | 3     | ξ̇_d                                      | m/s    |
    | ref_acceleration | 3     | ξ̈_d                                      | m/s²   |
    | ref_jerk         | 3     | ξ⃛_d                                      | m/s³   |
    | ref_rotation     | 9     | R_d, row-major                           | –      |
    | ref_body_rates   | 3     | ω_d                                      | rad/s  |

    ## Rewards
    {rewards}

    ## Starting State
    ``Hover``: at the origin ± U(1 m) per axis, velocity ± U(0.5 m/s), ZYX angles ± U(0.3, 0.3, 0.5 rad),
    rates ± U(0.3 rad/s), rotors at hover speed; the setpoint is the origin, level.
    ``Track``: the report's initial condition z0 = 1 m, (φ, θ, ψ) = (0.5, 0.5, 0.5) rad, at rest,
    ± U(0.2 m, 0.2 m/s, 0.1 rad, 0.1 rad/s); the reference is z_d = cos t with x_d = y_d = 0 and level
    attitude. ``reset(options={"initial_state": "nominal"})`` pins the report's condition (or pass a state).

    ## Episode End
    {episode_end}

    ## Disturbances
    {disturbances}
    Wind and gusts act through a quadratic body drag −½ρ·C_dA·‖v − w‖(v − w) (C_dA 0.05 m² by default,
    assumed).

    ## Arguments
    {arguments}

    ## Version History
    * v1: The ``firefly`` preset's yaw inertia I_zz corrected from RotorS's 0.0977 kg·m², which violates the
      rigid-body triangle inequality, to I_xx + I_yy = 0.0806492 kg·m² (docs/physics.md §4). v0 is no longer
      registered: no rigid body has its inertia.
    * v0: Initial version.

    Example:
        >>> import gymnasium as gym, rwvtol_gym
        >>> env = gym.make("rwvtol/Hexacopter-Hover-v1")
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape
        (51,)
    """

    vehicle_spec = SPEC
    task_factories = {"Hover": hover_task, "Track": track_task}


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> RotorcraftVectorEnv:
    """The native VectorEnv of :class:`HexacopterEnv` (the ids' ``vector_entry_point``)."""
    return RotorcraftVectorEnv(HexacopterEnv, num_envs=num_envs, **kwargs)
