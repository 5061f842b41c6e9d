"""Vehicle models: one module per vehicle, each a pure model that knows nothing of Gymnasium.

Every module provides the same interface (see ``helicopter``, ``hexacopter``, ``tiltquad``)::

    Params, PRESETS, get_params(name_or_params)
    STATE_SIZE, INPUT_SIZE, INPUT_NAMES
    derivative(state, inputs, params) -> state_dot      # batch-first, pure
    project(state) -> state                             # attitude re-orthonormalisation
    make_state(position, velocity, rotation, body_rates, params, **extras) -> state
    position(state), velocity(state), rotation(state), body_rates(state)   # world p, world v, R, ω
    hover_state(params, position=(0, 0, 0)) -> state
    hover_inputs(params) -> inputs
    command_bounds(params) -> (low, high)               # the env's physical command (what actions map to)
    command_to_inputs(command, params) -> inputs        # env command -> model inputs
    inputs_to_command(inputs, params) -> command
"""
