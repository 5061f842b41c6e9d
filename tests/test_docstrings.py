"""The vehicle envs' docstrings: the shared sections filled in once, with each vehicle's own numbers."""

import dataclasses
import doctest
import inspect
import re

import numpy as np
import pytest

from rwvtol_gym.envs import docstrings
from rwvtol_gym.envs.core import RewardWeights
from rwvtol_gym.envs.helicopter_env import HelicopterEnv
from rwvtol_gym.envs.hexacopter_env import HexacopterEnv
from rwvtol_gym.envs.tiltquad_env import TiltQuadEnv

ENVS = (HelicopterEnv, HexacopterEnv, TiltQuadEnv)
SECTIONS = ("Description", "Action Space", "Observation Space", "Rewards", "Starting State", "Episode End",
            "Disturbances", "Arguments", "Version History")  # fmt: skip


@pytest.mark.parametrize("cls", ENVS, ids=lambda c: c.__name__)
def test_docstring_has_every_section_in_order_with_the_vehicles_numbers(cls):
    doc = inspect.cleandoc(cls.__doc__)
    assert re.findall(r"^## (.+)$", doc, flags=re.M) == list(SECTIONS)
    assert not re.findall(r"^\s*\{\w+\}\s*$", doc, flags=re.M)  # no placeholder left
    spec = cls.vehicle_spec
    assert f"tilt beyond {np.rad2deg(spec.limits.tilt):g}°" in doc
    assert re.search(rf'^\| params +\| str or Params +\| "{spec.default_params}" ', doc, flags=re.M)
    for name in spec.module.PRESETS:
        assert f'"{name}"' in doc
    for field in dataclasses.fields(RewardWeights):  # every weight documented, with its default
        assert re.search(rf"^\| \S+ +\| ``{field.name}`` +\| {field.default:g} ", doc, flags=re.M), field.name
    assert doc.count("Dryden gusts") == 1 and doc.count("## Rewards") == 1


@pytest.mark.parametrize("cls", ENVS, ids=lambda c: c.__name__)
def test_docstring_example_runs(cls):
    (test,) = doctest.DocTestFinder(recurse=False).find(cls, cls.__name__)
    result = doctest.DocTestRunner().run(test)
    assert result.failed == 0 and result.attempted > 0


def test_a_missing_or_unknown_placeholder_is_an_error():
    class Missing(HelicopterEnv):
        """## Rewards
        {rewards}
        """

    with pytest.raises(ValueError, match="episode_end"):
        docstrings.shared_sections(Missing)

    class Unknown(HelicopterEnv):
        """{rewards}
        {episode_end}
        {disturbances}
        {arguments}
        {reward}
        """

    with pytest.raises(ValueError, match="reward"):
        docstrings.shared_sections(Unknown)
