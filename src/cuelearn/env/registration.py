"""Registration of ``cuelearn/Pool-v0`` with Gymnasium.

``register_envs()`` registers the single env (``entry_point``) and the native
vector env (``vector_entry_point``). It imports nothing but Gymnasium's
registry (the env classes load when an env is made), is idempotent, and is
the function pyproject's ``gymnasium.envs`` entry point names.

Gymnasium 1.x no longer reads that entry-point group on import (its plugin
loader was removed in 1.0), so the environment is registered when
``cuelearn.env`` is imported, which also makes the module-prefixed id work
in a fresh interpreter with no import of cuelearn first::

    gymnasium.make("cuelearn.env:cuelearn/Pool-v0")
"""

from __future__ import annotations

ENV_ID = "cuelearn/Pool-v0"

__all__ = ["ENV_ID", "register_envs"]


def register_envs() -> None:
    """Register ``cuelearn/Pool-v0`` (once)."""
    from gymnasium.envs.registration import register, registry

    if ENV_ID in registry:
        return
    register(
        id=ENV_ID,
        entry_point="cuelearn.env.pool_env:PoolEnv",
        vector_entry_point="cuelearn.env.vector_env:PoolVectorEnv",
    )
