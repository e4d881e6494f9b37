"""The layers as the README draws them: a numpy core, an environment layer on it, the learning code on top."""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("gymnasium", "pettingzoo", "torch", "matplotlib")


def loaded_after(statement: str) -> list[str]:
    code = f"import sys\n{statement}\nimport json\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_the_core_imports_no_environment_learning_or_plotting_library():
    assert loaded_after("import marine_pz.core") == []
    assert loaded_after("import marine_pz.rules, marine_pz.world, marine_pz.scenarios") == []
    assert loaded_after("import marine_pz") == []


def test_the_environment_layer_does_not_load_torch_or_matplotlib():
    assert loaded_after("import marine_pz.envs") == ["gymnasium", "pettingzoo"]


def test_the_gymnasium_id_is_registered_by_import_marine_pz_whichever_comes_first():
    for statement in ("import marine_pz, gymnasium", "import gymnasium, marine_pz"):
        code = f"{statement}\nprint(marine_pz.SINGLE_SHIP_ID in gymnasium.registry)"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        assert out.strip() == "True", statement


def imported_modules(package: str) -> set[str]:
    """Every module the files of ``marine_pz/<package>`` import (absolute imports, any depth in the file)."""
    import ast
    from pathlib import Path

    import marine_pz

    found = set()
    for path in (Path(marine_pz.__file__).parent / package).glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module)
    return found


def test_neither_the_core_nor_the_environment_layer_imports_the_learning_layer():
    # Policy-steered traffic reaches the world through marine_pz.world.traffic, which the learning layer
    # implements and plugs in through an entry point: no file of the lower layers names it.
    for package in ("core", "envs"):
        learning = sorted(m for m in imported_modules(package) if m.startswith(("marine_pz.rl", "torch")))
        assert learning == [], (package, learning)


def test_a_policy_steered_parallel_env_loads_its_traffic_through_the_entry_point():
    code = (
        "import sys, marine_pz\n"
        "env = marine_pz.parallel_env(mover_policy='checkpoints/shared_policy.pt', n_movers=2)\n"
        "env.reset(seed=0)\n"
        "env.step({a: 0 for a in env.agents})\n"
        "print(type(env.world.traffic).__module__, type(env.world.traffic).__name__)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "marine_pz.rl.policy PolicyMovers"
