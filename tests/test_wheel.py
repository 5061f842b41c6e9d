"""The built wheel works outside the repository, with the shipped agents inside it.

The wheel is built from a copy of the working tree (``pip wheel --no-deps --no-build-isolation``: no network),
installed with ``pip install --no-deps --target``, and used from a directory outside the repository with only
that copy on ``PYTHONPATH`` (the venv supplies the dependencies): the README's quick-start snippet runs, and a
one-episode benchmark scores an agent that ``rwvtol_gym.policies.AGENTS_DIR`` finds in the installed package.
It is skipped only where the build tools are missing (no setuptools able to write a wheel).
"""

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
from setuptools import find_packages

ROOT = Path(__file__).resolve().parent.parent
RUN = "ppo/rwvtol/Helicopter-Track-v0/seed-0"  # a shipped run (the benchmark below scores every seed of its env)
COPY_IGNORE = shutil.ignore_patterns(
    ".git", ".venv", "results", "runs", "logs", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", ".hypothesis"
)


def _can_build_wheels() -> bool:
    """setuptools writes wheels itself from 70.1; older ones need the ``wheel`` package."""
    return importlib.util.find_spec("setuptools.command.bdist_wheel") is not None or (
        importlib.util.find_spec("wheel") is not None
    )


def test_the_package_list_names_every_package():
    """``pyproject.toml`` lists the packages (one is mapped to agents/): a new subpackage must be added there."""
    tomllib = pytest.importorskip("tomllib" if sys.version_info >= (3, 11) else "tomli")
    setuptools_cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = set(find_packages(str(ROOT), include=["rwvtol_gym*", "baselines*"]))
    missing = found - set(setuptools_cfg["packages"])
    assert not missing, f"add to [tool.setuptools] packages in pyproject.toml: {sorted(missing)}"
    assert setuptools_cfg["package-dir"] == {"rwvtol_gym.agents": "agents"}


@pytest.mark.skipif(not _can_build_wheels(), reason="no setuptools that can build a wheel (setuptools>=70.1 or wheel)")
def test_the_installed_wheel_runs_the_quick_start_and_benchmarks_a_shipped_agent(tmp_path):
    src, dist, site, cwd = (tmp_path / d for d in ("src", "dist", "site", "elsewhere"))
    shutil.copytree(ROOT, src, ignore=COPY_IGNORE)
    # Training by-products a run in progress can leave: the wheel must not carry them.
    run = src / "agents" / RUN
    (run / "checkpoints" / "steps_1").mkdir(parents=True)
    (run / "checkpoints" / "steps_1" / "model.zip").write_bytes(b"checkpoint")
    (run / "events.out.tfevents.1.host").write_bytes(b"events")
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input", "-q"]
    build = [*pip, "wheel", "--no-deps", "--no-build-isolation", "--wheel-dir", str(dist), str(src)]
    subprocess.run(build, check=True, cwd=tmp_path, timeout=300)
    (wheel,) = dist.glob("rwvtol_gym-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    packaged = f"rwvtol_gym/agents/{RUN}"
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "evaluation.json", "README.md"):
        assert f"{packaged}/{name}" in names
    assert "rwvtol_gym/agents/hyperparams/ppo.yml" in names and "baselines/__init__.py" in names
    assert not [n for n in names if "/checkpoints/" in n or "tfevents" in n]
    assert not [n for n in names if n.startswith(("tests/", "agents/"))]

    subprocess.run([*pip, "install", "--no-deps", "--no-compile", "--target", str(site), str(wheel)], check=True)
    cwd.mkdir()
    readme = (ROOT / "README.md").read_text()
    quick_start = re.search(r"## Usage\n+```python\n(.*?)```", readme, flags=re.DOTALL).group(1)
    script = textwrap.dedent(
        f"""
        import json, sys
        from pathlib import Path

        import baselines
        import rwvtol_gym
        from rwvtol_gym import benchmark, policies

        site = Path({str(site)!r}).resolve()
        for module in (rwvtol_gym, baselines, policies):
            assert Path(module.__file__).resolve().is_relative_to(site), module.__file__
        assert policies.AGENTS_DIR == site / "rwvtol_gym" / "agents", policies.AGENTS_DIR
        """
    )
    script += quick_start + textwrap.dedent(
        """
        runs = policies.shipped_agents("rwvtol/Helicopter-Track-v0")
        results = benchmark.run(["rwvtol/Helicopter-Track-v0"], episodes=1, seed=benchmark.BENCHMARK_SEED)
        print(json.dumps({
            "runs": {label: [str(p) for p in seeds.values()] for label, seeds in runs.items()},
            "policies": [[r["policy"], r["training_seed"], r["aggregate"]["episodes"]] for r in results],
            "agents_dir": str(policies.AGENTS_DIR),
        }))
        """
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    # The copy is at a new path, so numba's on-disk cache misses and compiling every kernel would take most of a
    # minute on a small machine: run interpreted (the compiled path has its own tests, test_compiled.py).
    env.update(PYTHONPATH=str(site), NUMBA_DISABLE_JIT="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", script], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    from rwvtol_gym.policies import AGENTS_DIR, shipped_agents

    shipped = shipped_agents("rwvtol/Helicopter-Track-v0")  # what the checkout ships, read in this process
    packaged = site.resolve() / "rwvtol_gym" / "agents"
    expected = {
        label: [str(packaged / p.relative_to(AGENTS_DIR)) for p in seeds.values()] for label, seeds in shipped.items()
    }
    assert report["runs"] == expected and str(packaged / RUN) in expected["PPO"]
    agents = [[label, seed, 1] for label, seeds in shipped.items() for seed in seeds]
    assert report["policies"] == [["baseline", None, 1], ["rival", None, 1], *agents]
