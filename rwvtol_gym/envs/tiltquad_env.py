"""``rwvtol/TiltQuad-Hover-v0`` and ``rwvtol/TiltQuad-Track-v0``: the quadrotor with tilting propellers."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwvtol_gym import spatial
from rwvtol_gym.envs.core import InitialStateRanges, Limits, NominalState, Task, VehicleSpec
from rwvtol_gym.envs.docstrings import shared_sections
from rwvtol_gym.envs.rotorcraft_env import RotorcraftEnv
from rwvtol_gym.envs.vector import RotorcraftVectorEnv
from rwvtol_gym.envs.wrench import BodyWrenchActions, PrioritisedWrenchActions
from rwvtol_gym.tasks import Setpoint, Sinusoid
from rwvtol_gym.vehicles import tiltquad


def _tilt_bound(params: Any = None) -> float:
    return float(np.pi)  # α stays within the tilt stops (≤ π/2 in every preset); π is a safe Box bound


SPEC = VehicleSpec(
    name="TiltQuad",
    module=tiltquad,
    default_params="realistic",
    command_names=tiltquad.COMMAND_NAMES,
    extras={"tilt_angles": (lambda state, params: tiltquad.tilt_angles(state), _tilt_bound())},
    # No tilt termination short of 90°: the over-actuated vehicle holds tilted poses.
    limits=Limits(tilt=np.deg2rad(90.0)),
    rotor_positions=lambda state, params: tiltquad.propeller_positions(params),
    action_interfaces={"wrench": BodyWrenchActions, "wrench_prioritised": PrioritisedWrenchActions},
)


def hover_task(params: tiltquad.Params) -> Task:
    """Hold the origin at a random attitude (roll, pitch within ±0.2 rad, yaw within ±0.5 rad)."""
    return Task(name="Hover", trajectory=Setpoint(), setpoint_euler_range=(0.2, 0.2, 0.5))


def track_task(params: tiltquad.Params) -> Task:
    """The report's task (§4.3): x_d = cos t, z_d = sin t, R_d = Rx(+0.1), from p0 = (1, 0, 0), v0 = (0, 0, 1)."""
    trajectory = Sinusoid(
        amplitude=(1.0, 0.0, 1.0),
        frequency=(1.0, 1.0, 1.0),
        phase=(0.0, 0.0, -np.pi / 2.0),
        rotation=spatial.rot_x(0.1),
        name="report: x_d = cos t, z_d = sin t, R_d = Rx(0.1)",
    )
    return Task(
        name="Track",
        trajectory=trajectory,
        nominal=NominalState(position=(1.0, 0.0, 0.0), velocity=(0.0, 0.0, 1.0)),
        ranges=InitialStateRanges(
            position=(0.2, 0.2, 0.2), velocity=(0.2, 0.2, 0.2), euler=(0.1, 0.1, 0.1), body_rates=(0.1, 0.1, 0.1)
        ),
    )


@shared_sections
class TiltQuadEnv(RotorcraftEnv):
    """Quadrotor with four tilting propellers (report §3.4, Ryll et al. 2012): over-actuated, 8 inputs.

    ## Description
    A "+" quadrotor whose four propeller groups tilt about their arms. With the tilts it can produce force
    in any direction of the body and so hold position and attitude independently: the ``Hover`` task asks
    for a random *tilted* pose, a task an ordinary multirotor cannot do. Dynamics: docs/physics.md §3 (the
    report's simplified model with corrected F(α), τ(α) and ω×Iω kept), RK4 at ``physics_hz`` with the
    action held over each control period. Default airframe: the ``realistic`` preset (2.62 kg).

    ## Action Space
    ``Box(-1, 1, (8,), float32)``, mapped affinely to the physical command (``action_to_command``; inverse
    ``command_to_action``); out-of-range actions are clipped, non-finite actions raise ``ValueError``.
    Each propeller spins in its own direction σ = (+1, −1, +1, −1): the model input is w_i = σ_i ω̄_i².

    | Num | Action                       | Min (-1)         | Max (+1)          | Unit  |
    |-----|------------------------------|------------------|-------------------|-------|
    | 0-3 | rotor speed ω̄_1..ω̄_4        | rotor_speed_min  | rotor_speed_max   | rad/s |
    | 4-7 | tilt rate α̇_1..α̇_4          | −tilt_rate_limit | tilt_rate_limit   | rad/s |

    (``realistic``: ω̄ ∈ [104.7, 1047], α̇ ∈ [−6, 6]; tilt angles stop at ±π/3.)

    With ``action_interface="wrench"`` the actions are ``Box(-1, 1, (6,), float32)`` instead: a body force
    ``m g (Rᵀe3 + (½, ½, 1) ⊙ a₀₋₂)`` (gravity compensated, so ``a = 0`` hovers at any attitude) and a body
    torque ``1 N·m · a₃₋₅``, which a static allocation and tilt servos turn into the command above before each
    step (:mod:`rwvtol_gym.envs.wrench`). ``action_interface="wrench_prioritised"`` is the same wrench through an
    allocation that scales the sideways force back where the tilts would pass their stops, so that the torque
    asked for is realised. ``observation_frame="setpoint"`` (which needs either) observes the
    world-frame blocks in the setpoint's axes, R as ``R_dᵀR`` and R_d as the identity.

    ## Observation Space
    ``Box(float32)`` of named blocks (``observation_layout`` gives the slices; ``decode_observation``
    returns physical quantities), all in SI units, world frame unless stated:

    | Block            | Size | Content                                  | Unit   |
    |------------------|------|------------------------------------------|--------|
    | position_error   | 3    | p − p_d                                  | m      |
    | velocity_error   | 3    | ṗ − ṗ_d                                  | m/s    |
    | rotation         | 9    | R (body → world), row-major              | –      |
    | attitude_error   | 3    | e_R = ½ vee(RᵀR_d − R_dᵀR), body axes    | –      |
    | body_rates       | 3    | ω                                        | rad/s  |
    | tilt_angles      | 4    | α_1..α_4                                 | rad    |
    | ref_position     | 3    | p_d                                      | m      |
    | ref_velocity     | 3    | ṗ_d                                      | m/s    |
    | ref_acceleration | 3    | p̈_d                                      | m/s²   |
    | ref_jerk         | 3    | p⃛_d                                      | m/s³   |
    | ref_rotation     | 9    | R_d, row-major                           | –      |
    | ref_body_rates   | 3    | ω_d                                      | rad/s  |

    ## Rewards
    {rewards}

    ## Starting State
    ``Hover``: at the origin ± U(1 m) per axis, velocity ± U(0.5 m/s), ZYX angles ± U(0.3, 0.3, 0.5 rad),
    rates ± U(0.3 rad/s), tilts 0; the setpoint is the origin with R_d = ZYX(±U(0.2, 0.2, 0.5 rad)).
    ``Track``: the report's initial condition p0 = (1, 0, 0), v0 = (0, 0, 1), R0 = I ± U(0.2 m, 0.2 m/s,
    0.1 rad, 0.1 rad/s); ``reset(options={"initial_state": "nominal"})`` pins it exactly (or pass a state).

    ## Episode End
    {episode_end}

    ## Disturbances
    {disturbances}
    Wind and gusts act through a quadratic body drag −½ρ·C_dA·‖v − w‖(v − w) (C_dA 0.05 m² by default,
    assumed).

    ## Arguments
    {arguments}

    ## Version History
    * v0: Initial version.

    Example:
        >>> import gymnasium as gym, rwvtol_gym
        >>> env = gym.make("rwvtol/TiltQuad-Hover-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape
        (49,)
    """

    vehicle_spec = SPEC
    task_factories = {"Hover": hover_task, "Track": track_task}


def make_vector_env(num_envs: int = 1, **kwargs: Any) -> RotorcraftVectorEnv:
    """The native VectorEnv of :class:`TiltQuadEnv` (the ids' ``vector_entry_point``)."""
    return RotorcraftVectorEnv(TiltQuadEnv, num_envs=num_envs, **kwargs)
