"""One thread for every library the benchmark times: the limits are set before any module of the benchmark
loads numpy, whose thread pools are sized when it is first imported."""

from __future__ import annotations

import os
import sys

__all__ = ["PRELOADED_UNLIMITED", "THREAD_VARS"]

THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
PRELOADED_UNLIMITED = "numpy" in sys.modules and any(var not in os.environ for var in THREAD_VARS)
"""numpy was already loaded (``python -m marine_pz.bench`` imports the ``marine_pz`` package first), its thread
pools sized without these limits: :func:`marine_pz.bench.cli.restart_with_thread_limits` restarts the process
with them."""
for _var in THREAD_VARS:
    os.environ.setdefault(_var, "1")
