"""Registries of collision models: one per event kind, name -> compiled resolver.

Every model of a kind is an ``@njit`` function with that kind's signature
(``Registry.signature``); it changes the state arrays in place. A registry
numbers its models in order (the integer code the compiled engine receives)
and builds ``dispatch(code, <signature>)``, one compiled function that calls
the model with that code. Numba's first-class function values would make
every call indirect; the dispatcher is a chain of ``if code == k`` tests over
functions known at compile time, inlined into its caller, so the engine calls
a model directly (and is cached on disk like the rest: ``_cache.py`` drops
that cache when any physics source changes, this registry included).
"""

from __future__ import annotations

from numba import njit


def _chain(funcs, first: int, args: str):
    """``dispatch(code, <args>)``: calls ``funcs[code - first]``. Written out
    with the kind's own argument names (not ``*args``) so that numba can
    inline it into the caller: every uninlined call that passes arrays costs
    atomic reference-count updates."""
    head = funcs[0]
    if len(funcs) == 1:
        src = f"def dispatch(code, {args}):\n    head({args})\n"
        scope = {"head": head}
    else:
        src = (f"def dispatch(code, {args}):\n    if code == {first}:\n        head({args})\n"
               f"    else:\n        rest(code, {args})\n")
        scope = {"head": head, "rest": _chain(funcs[1:], first + 1, args)}
    exec(compile(src, f"<{head.__name__} dispatch>", "exec"), scope)
    return njit(inline="always")(scope["dispatch"])


class Registry:
    """The models of one event kind: ``codes`` (name -> int), ``models``
    (name -> compiled resolver), ``default`` and the compiled ``dispatch``.
    An unknown code runs the last model (codes come from ``code()``)."""

    def __init__(self, kind: str, signature: str, models: dict, default: str):
        if default not in models:
            raise ValueError(f"default {kind} model {default!r} is not registered")
        self.kind = kind
        self.signature = signature
        self.models = dict(models)
        self.codes = {name: k for k, name in enumerate(self.models)}
        self.default = default
        self.dispatch = _chain(tuple(self.models.values()), 0, signature.strip("()"))

    def code(self, name: str) -> int:
        """The integer code of model ``name``; ValueError if it is not registered."""
        try:
            return self.codes[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown {self.kind} model {name!r}; known: {', '.join(self.codes)}") from None

    def __contains__(self, name) -> bool:
        return name in self.codes

    def __iter__(self):
        return iter(self.codes)
