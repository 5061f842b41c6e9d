"""rwvtol-gym: Gymnasium environments for unconventional rotary-wing VTOL vehicles.

Importing the package registers six environments, ``rwvtol/<Vehicle>-<Task>-v<N>`` for the vehicles
``Helicopter``, ``Hexacopter``, ``TiltQuad`` and the tasks ``Hover`` and ``Track`` (``ENV_IDS``; the version of
each vehicle is in ``VERSIONS``)::

    import gymnasium as gym
    import rwvtol_gym  # noqa: F401  (registers the ids)

    env = gym.make("rwvtol/Hexacopter-Hover-v1")
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

#: The package's own API (``help(rwvtol_gym)`` and ``from rwvtol_gym import *`` show these, not Gymnasium's
#: ``register``/``registry`` imported below). The vehicles, envs and tools are submodules.
__all__ = ["ENV_IDS", "EPISODE_STEPS", "TASKS", "VEHICLES", "VERSIONS", "__version__"]

VEHICLES = {
    "Helicopter": "rwvtol_gym.envs.helicopter_env",
    "Hexacopter": "rwvtol_gym.envs.hexacopter_env",
    "TiltQuad": "rwvtol_gym.envs.tiltquad_env",
}
TASKS = ("Hover", "Track")
EPISODE_STEPS = 1000  # 10 s at the default 100 Hz control
#: Each vehicle's env version (its class docstring's Version History says what changed). Hexacopter v1: the
#: Firefly's yaw inertia corrected to a physical value; v0 was retired with it, since its airframe could not exist.
VERSIONS = {"Helicopter": 0, "Hexacopter": 1, "TiltQuad": 0}

ENV_IDS = tuple(f"rwvtol/{vehicle}-{task}-v{VERSIONS[vehicle]}" for vehicle in VEHICLES for task in TASKS)


def _register_all() -> None:
    for vehicle, module in VEHICLES.items():
        for task in TASKS:
            env_id = f"rwvtol/{vehicle}-{task}-v{VERSIONS[vehicle]}"
            if env_id in registry:
                continue
            register(
                id=env_id,
                entry_point=f"{module}:{vehicle}Env",
                vector_entry_point=f"{module}:make_vector_env",
                kwargs={"task": task},
                max_episode_steps=EPISODE_STEPS,
            )


_register_all()
