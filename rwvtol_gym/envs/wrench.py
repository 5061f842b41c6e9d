"""Body-wrench actions for the tilting-propeller quadrotor (``action_interface="wrench"``, ``"wrench_prioritised"``).

The vehicle's own actions are eight actuator commands (rotor speeds and tilt RATES): to hold a tilted pose an
actor must find four tilt angles and four speeds that together give the wanted force and torque, and keep the
tilts there by rate commands. This interface lets it ask for the wrench instead, as a flight controller's outer
loop asks its allocation (Ryll et al. 2016; Kamel et al. 2018)::

    f_B = m g (Rᵀe3 + (½, ½, 1) ⊙ a₀₋₂)        body force (N), gravity compensated in the present attitude
    τ_B = 1 N·m · a₃₋₅                        body torque (N·m)

for actions ``a ∈ [−1, 1]⁶`` (clipped). ``a = 0`` asks for the hover wrench at ANY attitude, so a policy does
not have to learn how gravity's direction in body axes turns with the pose. The static allocation
(:func:`rwvtol_gym.vehicles.tiltquad.static_allocation`) turns the wrench into virtual inputs ``(c, s)`` and
desired tilts ``α_d``; each rotor is commanded the speed ``√‖(c_i, s_i)‖`` of that thrust, clipped to its range,
and each tilt servo the rate ``20 s⁻¹·(α_d − α)`` (:data:`SERVO_GAIN`, the rival controller's), clipped. The
resulting command goes through the vehicle's action map into the unchanged step: rewards and terminations are
the env's own, with the effort and smoothness terms on the vehicle's eight actuator actions.

The minimum-norm solution asks for tilts beyond the stops where the body force has a large sideways part;
:class:`BodyWrenchActions` clips them, which realises a different force and torque than asked for, and an
attitude loop can then lose the attitude (the TD3 TiltQuad-Hover agents trained on it crash in 27 of 1,000
episodes, the same policies through the prioritised allocation in 4; docs/learning.md).
:class:`PrioritisedWrenchActions` (``action_interface="wrench_prioritised"``) scales the sideways force back
instead, and the torque only where that is not enough
(:func:`rwvtol_gym.vehicles.tiltquad.prioritised_allocation`); it equals the other wherever the wrench is
feasible.

The allocation reads the true attitude and tilts of the state (an onboard loop with its own sensors; under the
``sensor_noise`` disturbance only the policy's observation is noisy) and the nominal parameters (the flight
software's model, as the vehicle's command map does under parameter mismatch).
"""

from __future__ import annotations

import numpy as np

from rwvtol_gym.vehicles import tiltquad

#: Body-force action scale per axis, in units of the weight m g (x, y: half the weight sideways; z: ±the weight).
FORCE_SCALE = np.array([0.5, 0.5, 1.0])
#: Body-torque action scale (N·m) per axis.
TORQUE_SCALE = 1.0
#: k_α of the tilt servo loop ``α̇ = k_α (α_d − α)`` (1/s): 50 ms, as the rival controller's.
SERVO_GAIN = 20.0

_HOVER_ACTION = np.zeros(6)
_HOVER_ACTION.setflags(write=False)


class BodyWrenchActions:
    """Six-dimensional body-wrench actions mapped to the tilt-quad's physical command (module docstring).

    Args:
        params: The vehicle's nominal parameters.
        control_dt: Control period (s) over which a command is held.
    """

    #: Number of action entries: body force (3), then body torque (3).
    size = 6
    #: The action of the hover wrench (at any attitude: gravity is compensated).
    trim_action = _HOVER_ACTION

    def __init__(self, params: tiltquad.Params, control_dt: float) -> None:
        self.params = params
        self.control_dt = float(control_dt)
        self._weight = params.mass * params.gravity

    def body_wrench(self, state: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The body force (N) and torque (N·m) actions ``(N, 6)`` ask for in states ``(N, 22)``, each ``(N, 3)``."""
        a = np.clip(action, -1.0, 1.0)
        up = tiltquad.rotation(state)[:, 2, :]  # Rᵀe3: world up in body axes (the third row of R)
        return self._weight * (up + FORCE_SCALE * a[:, :3]), TORQUE_SCALE * a[:, 3:]

    @staticmethod
    def allocate(
        force: np.ndarray, torque: np.ndarray, params: tiltquad.Params
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The virtual inputs ``(c, s)`` and desired tilts of a body wrench: the minimum-norm solution, its tilts
        clipped to the stops (:func:`rwvtol_gym.vehicles.tiltquad.static_allocation`)."""
        return tiltquad.static_allocation(force, torque, params)

    def command(self, state: np.ndarray, action: np.ndarray) -> np.ndarray:
        """Rotor speed magnitudes (rad/s) and tilt rates (rad/s), ``(N, 8)``, for actions ``(N, 6)``."""
        p = self.params
        force, torque = self.body_wrench(state, action)
        c, s, alpha_d = self.allocate(force, torque, p)
        speed = np.clip(np.sqrt(np.hypot(c, s)), p.rotor_speed_min, p.rotor_speed_max)
        rate = tiltquad.tilt_servo_rates(alpha_d, tiltquad.tilt_angles(state), p, SERVO_GAIN, self.control_dt)
        return np.concatenate([speed, rate], axis=1)


class PrioritisedWrenchActions(BodyWrenchActions):
    """:class:`BodyWrenchActions` through the prioritised allocation (``action_interface="wrench_prioritised"``).

    Where the wrench asked for needs tilts beyond the stops, the sideways body force (and, if need be, the
    torque) is scaled back until it does not (:func:`rwvtol_gym.vehicles.tiltquad.prioritised_allocation`), so
    the torque asked for is the torque realised; elsewhere the command is :class:`BodyWrenchActions`' exactly.

    Raises:
        ValueError: If the parameters' ``tilt_limit`` exceeds π/2.
    """

    def __init__(self, params: tiltquad.Params, control_dt: float) -> None:
        if params.tilt_limit > np.pi / 2.0:
            raise ValueError(
                f"action_interface='wrench_prioritised' needs Params.tilt_limit <= pi/2, got {params.tilt_limit}"
            )
        super().__init__(params, control_dt)

    @staticmethod
    def allocate(
        force: np.ndarray, torque: np.ndarray, params: tiltquad.Params
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The prioritised allocation (:func:`rwvtol_gym.vehicles.tiltquad.prioritised_allocation`)."""
        return tiltquad.prioritised_allocation(force, torque, params)
