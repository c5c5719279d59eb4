"""Registration of ``cuelearn/Pool-v0`` with Gymnasium.

``register_envs()`` registers the single env (``entry_point``) and the native
vector env (``vector_entry_point``). It imports nothing but Gymnasium's
registry (the env classes load when an env is made), is idempotent, and is
the function pyproject's ``gymnasium.envs`` entry point names.

Gymnasium 1.x no longer reads that entry-point group on import (its plugin
loader was removed in 1.0). The install therefore also places a small
``.pth`` hook (``cuelearn._gymnasium_plugin``) that registers the
environment as soon as Gymnasium is imported, so
``gymnasium.make("cuelearn/Pool-v0")`` works in a fresh interpreter with no
import of cuelearn first; importing ``cuelearn.env`` registers it too, and
the module-prefixed id ``"cuelearn.env:cuelearn/Pool-v0"`` works anywhere.
"""

from __future__ import annotations

from .._gymnasium_plugin import ENV_ID, register_envs

__all__ = ["ENV_ID", "register_envs"]
