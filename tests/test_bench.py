"""``python -m marine_pz.bench``: its JSON line, ``--only`` and the ``null`` of a peer that is not installed.

No timing thresholds: the figures depend on the machine; only their presence and type are checked.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

FIGURES = (
    "vector_agent_steps_per_s",
    "parallel_single_steps_per_s",
    "parallel_multi_agent_steps_per_s",
    "parallel_shield_steps_per_s",
    "mpe2_simple_spread_agent_steps_per_s",
    "vmas_navigation_agent_steps_per_s",
)
PEERS = FIGURES[-2:]
"""The peer simulators' figures (the ``bench`` extra)."""
TIMEOUT_S = 300


def _spawn(*args: str) -> subprocess.CompletedProcess[str]:
    """Run ``python ARGS`` on one thread and return the finished process, whatever its exit status."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=TIMEOUT_S, check=False
    )


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    """:func:`_spawn`, asserting that the process succeeded."""
    proc = _spawn(*args)
    assert proc.returncode == 0, proc.stderr
    return proc


def _last_json(proc: subprocess.CompletedProcess[str]) -> dict:
    """The JSON object on the last stdout line."""
    lines = proc.stdout.strip().splitlines()
    assert lines, proc.stderr
    return json.loads(lines[-1])


def _assert_positive_float(value: object, name: str) -> None:
    assert isinstance(value, float), f"{name} = {value!r}"
    assert value > 0.0, f"{name} = {value!r}"


def test_json_has_every_figure_as_a_positive_number() -> None:
    proc = _run("-m", "marine_pz.bench", "--json", "--seconds", "0.2")
    result = _last_json(proc)
    for name in FIGURES:
        _assert_positive_float(result.get(name), name)
    assert isinstance(result["machine"], dict)
    assert result["machine"]["cpu_count"] == os.cpu_count()
    readable = proc.stdout.strip().splitlines()[:-1]
    assert any(line.startswith("machine:") for line in readable)
    for name in FIGURES:
        assert any(line.startswith(f"{name}:") for line in readable), name


@pytest.mark.parametrize("name", ["vector_agent_steps_per_s", "parallel_single_steps_per_s"])
def test_only_runs_that_figure(name: str) -> None:
    result = _last_json(_run("-m", "marine_pz.bench", "--json", "--seconds", "0.1", "--only", name))
    assert set(result) == {name, "machine"}
    _assert_positive_float(result[name], name)


def test_missing_peer_is_null_with_a_note() -> None:
    code = (
        "import sys; sys.modules['mpe2'] = None; sys.modules['vmas'] = None\n"
        "from marine_pz.bench import main\n"
        "main(sys.argv[1:])"
    )
    peers = PEERS
    only = [arg for peer in peers for arg in ("--only", peer)]
    proc = _run("-c", code, "--json", "--seconds", "0.1", *only)
    result = _last_json(proc)
    assert set(result) == {*peers, "machine"}
    assert all(result[peer] is None for peer in peers)
    assert proc.stdout.count('pip install "marine_pz[bench]"') == len(peers)


def test_incompatible_peer_is_an_error_naming_it() -> None:
    code = (
        "import sys, types; sys.modules['mpe2'] = types.ModuleType('mpe2')\n"
        "from marine_pz.bench import main\n"
        "main(sys.argv[1:])"
    )
    proc = _spawn("-c", code, "--json", "--seconds", "0.1", "--only", PEERS[0])
    assert proc.returncode != 0
    assert "mpe2 is installed but cannot be used" in proc.stderr
    assert "simple_spread_v3" in proc.stderr


def test_profile_splits_each_setup_into_parts_that_sum_to_the_whole() -> None:
    from marine_pz.bench import profile_split

    split = profile_split(seconds=0.3)
    assert set(split) == {"default ParallelEnv", "8-agent ParallelEnv", "single-learner PPO iteration (fast preset)"}
    for name, parts in split.items():
        total = parts.pop("total_us")
        assert total > 0, name
        assert sum(parts.values()) == pytest.approx(100.0, abs=1e-6), name
        # every part but the remainders is a time measured around a call: never negative
        assert all(share >= 0 for part, share in parts.items() if "rest" not in part and "dicts" not in part), parts
    world = split["default ParallelEnv"]
    assert world["world step (dynamics, outcomes)"] > 0 and world["world observe (grids, classes)"] > 0
    assert split["single-learner PPO iteration (fast preset)"]["update (epochs of minibatches)"] > 0
