"""Keep numba's on-disk cache consistent with the physics sources.

numba (``cache=True``) keys each compiled function on its own file's
modification time only; a function that calls into another module keeps a
stale copy of the callee after that module changes. Before the compiled
modules load, this hashes every physics source file and, if the hash differs
from the one recorded with the cache, drops the cached machine code so it is
rebuilt from the current sources.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
_STAMP = _ROOT / "__pycache__" / "numba-sources.sha256"


def _sources_digest() -> str:
    h = hashlib.sha256()
    for path in sorted(_ROOT.rglob("*.py")):
        h.update(str(path.relative_to(_ROOT)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def ensure_fresh_cache() -> None:
    try:
        digest = _sources_digest()
        if _STAMP.exists() and _STAMP.read_text().strip() == digest:
            return
        for pattern in ("*.nbi", "*.nbc"):
            for f in _ROOT.rglob(pattern):
                f.unlink(missing_ok=True)
        _STAMP.parent.mkdir(exist_ok=True)
        tmp = _STAMP.with_suffix(".tmp")
        tmp.write_text(digest)
        tmp.replace(_STAMP)
    except OSError:
        # a read-only install: numba falls back to its own cache rules
        pass


def warm() -> None:
    """Compile (or load) the simulator's kernels once, e.g. right after
    installing (the Makefile does), so that no later command waits for it."""
    from . import BallState, Strike, simulate, simulate_batch

    state = BallState.at_rest(["cue", "1"], [[0.5, 0.5], [0.5, 1.0]])
    simulate("pool-7ft", state, Strike("cue", 1.0, 90.0))
    simulate("pool-7ft", state, Strike("cue", 1.0, 90.0), record=False)
    batch = BallState(state.ids, state.pos[None], state.vel[None], state.spin[None], state.motion[None])
    simulate_batch("pool-7ft", batch, [[1.0, 90.0, 0.0, 0.0, 0.0]], 0)
