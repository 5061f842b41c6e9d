"""Vehicle models: one module per vehicle, each a pure model that knows nothing of Gymnasium.

Every module provides the same interface (see ``helicopter``, ``hexacopter``, ``tiltquad``)::

    Params, PRESETS, get_params(name_or_params)
    STATE_SIZE, INPUT_SIZE, INPUT_NAMES
    derivative(state, inputs, params, external=None) -> state_dot   # batch-first, pure
    project(state) -> state                             # attitude re-orthonormalisation
    integrate_rows(state, inputs, params, dt, n_steps, external=None) -> (state, diverged)
                                                        # compiled RK4 + project, the envs' hot path; params
                                                        # may be per-row vectors (N, P) of params_vector
    make_state(position, velocity, rotation, body_rates, params, **extras) -> state
    position(state), velocity(state), rotation(state), body_rates(state)   # world p, world v, R, ω
    kinematics(state) -> (..., 18)                      # (p, v, R row-major, ω) in one compiled pass
    hover_state(params, position=(0, 0, 0)) -> state
    hover_inputs(params) -> inputs
    command_bounds(params) -> (low, high)               # the env's physical command (what actions map to)
    command_to_inputs(command, params) -> inputs        # env command -> model inputs
    inputs_to_command(inputs, params) -> command
    params_vector(params) -> array                      # the parameters packed for the compiled kernels

``external`` is an optional wrench ``(..., 6)``: a force in the WORLD frame (N) and a torque in the BODY frame
(N·m) about the CoM, added to the vehicle's net force and torque (held constant over ``integrate_rows``).

Each model's equations are written once, as numba-compiled kernels over one vehicle (a state row, an input row,
the packed parameters); ``derivative`` and the other batch-first functions are thin wrappers over compiled loops
across rows (see :mod:`rwvtol_gym.integrators`). For the envs' fused step each module also has the compiled
``_control_row(x, command, pc, p, dt, n_steps, work, kin)``: one control period of one row (``command_to_inputs``
with the nominal vector ``pc``, the RK4 sub-steps with ``project`` on the row's own vector ``p``, ``kinematics``)
from the same kernels (:func:`rwvtol_gym.integrators.control_row`).
"""
