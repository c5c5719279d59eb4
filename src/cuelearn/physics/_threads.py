"""The default numba threading for ``simulate_batch``, set before numba starts
its threads (docs/benchmarks.md, "Threading").

OpenMP's default spin-waiting workers make a batch collapse when another
process wants the same cores; waiting passively costs little when the
machine is idle. So cuelearn sets ``OMP_WAIT_POLICY=passive`` unless the user
has set it. The layer itself stays numba's choice (tbb, else omp): the
``workqueue`` layer, as fast here, aborts the whole process when two Python
threads run parallel kernels at once, which a library cannot rule out.
"""

from __future__ import annotations

import os

DEFAULT_OMP_WAIT_POLICY = "passive"


def choose_default() -> None:
    """Set ``OMP_WAIT_POLICY`` where the user has not. The OpenMP runtime reads
    it when numba first runs a parallel kernel, so this must run before that
    (importing ``cuelearn.physics`` does)."""
    os.environ.setdefault("OMP_WAIT_POLICY", DEFAULT_OMP_WAIT_POLICY)
