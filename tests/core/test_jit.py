"""The kernels' cache stamp: numba checks a cached kernel against its own file only, while kernels call kernels of
other files and other folders; every cache entry carries the digest of every folder that holds kernels."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import marine_pz
from marine_pz.core import dynamics, jit
from marine_pz.perception import colregs, grid, rules_reading
from marine_pz.rules import encounters, verdicts
from marine_pz.world import observe, outcomes, spawn

PACKAGE = Path(marine_pz.__file__).parent
KERNELS = (dynamics.move_ships, grid.grid_kernel, colregs.classify_pair, rules_reading.rules_class,
           encounters.step_encounters, verdicts.judge_step, observe._observe, outcomes.outcomes,
           spawn.place_spawns)  # fmt: skip
"""A kernel of every folder that holds kernels, callers of kernels in other folders among them."""


def test_the_stamp_covers_every_file_of_every_folder_with_kernels():
    files = [p for folder in ("core", "rules", "perception", "world") for p in sorted((PACKAGE / folder).glob("*.py"))]
    assert jit.kernel_sources() == [p.resolve() for p in files]
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in files)).hexdigest()
    for kernel in KERNELS:
        assert kernel._cache._cache_file._source_stamp[1] == digest, kernel
    # Every folder whose files define a kernel is covered.
    with_kernels = {p.parent.name for p in PACKAGE.rglob("*.py") if "@kernel" in p.read_text()}
    assert with_kernels <= set(jit.KERNEL_FOLDERS), with_kernels - set(jit.KERNEL_FOLDERS)


def test_an_edit_in_one_folder_restamps_the_kernels_of_every_other(tmp_path):
    # A copy of the package whose rules folder gains a comment: the world's observation kernel (which calls the
    # perception and rules kernels) must carry another stamp, so that numba's cache of it is not reused.
    copy = tmp_path / "marine_pz"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    code = "from marine_pz.world import observe\nprint(observe._observe._cache._cache_file._source_stamp[1])"

    def stamp(root: Path) -> str:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root,
                             env={"PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(tmp_path / "cache")})  # fmt: skip
        return out.stdout.strip().splitlines()[-1]

    before = stamp(tmp_path)
    assert before == observe._observe._cache._cache_file._source_stamp[1]
    with (copy / "rules" / "verdicts.py").open("a") as f:
        f.write("# an edit\n")
    assert stamp(tmp_path) != before
