"""What happens at an event: one registry of models per event kind.

A model is one module with one compiled ``resolve`` function; to add one,
write the module and add its line to the registry of its kind below (the
engine dispatches by the registry's integer code, ``registry.py``).

=============  ==============================================  ==========================
kind           signature (arrays changed in place)              models (* default)
=============  ==============================================  ==========================
ball-ball      (pos, vel, spin, i, j, params)                   frictionless-elastic,
                                                                frictional-inelastic *
cushion        (vel, spin, i, nx, ny, params)                   han-2005 *
transition     (vel, spin, motion, i, to, params)               canonical *
pocket         (pos, vel, spin, motion, pocket, i, p, pockets,  canonical *
               params)
strike         (vel, spin, motion, i, strike, params)           instantaneous-point *
=============  ==============================================  ==========================

Shared steps around the models (contact placement, the moving-together
guard) are in ``core.py``.
"""

from .ball_ball import frictional_inelastic, frictionless_elastic
from .cushion import han_2005
from .pocket import canonical as pocket_canonical
from .registry import Registry
from .strike import instantaneous_point
from .transition import canonical as transition_canonical

BALL_BALL = Registry("ball-ball", "(pos, vel, spin, i, j, params)", {
    "frictionless-elastic": frictionless_elastic.resolve,
    "frictional-inelastic": frictional_inelastic.resolve,
}, default="frictional-inelastic")

CUSHION = Registry("cushion", "(vel, spin, i, nx, ny, params)", {
    "han-2005": han_2005.resolve,
}, default="han-2005")

TRANSITION = Registry("transition", "(vel, spin, motion, i, to, params)", {
    "canonical": transition_canonical.resolve,
}, default="canonical")

POCKET = Registry("pocket", "(pos, vel, spin, motion, pocket, i, p, pockets, params)", {
    "canonical": pocket_canonical.resolve,
}, default="canonical")

STRIKE = Registry("strike", "(vel, spin, motion, i, strike, params)", {
    "instantaneous-point": instantaneous_point.resolve,
}, default="instantaneous-point")

REGISTRIES = {"ball_ball": BALL_BALL, "cushion": CUSHION, "transition": TRANSITION, "pocket": POCKET,
              "strike": STRIKE}

# name -> code, as before the registries (public API)
BALL_BALL_MODELS = BALL_BALL.codes
CUSHION_MODELS = CUSHION.codes
DEFAULT_BALL_BALL = BALL_BALL.default
DEFAULT_CUSHION = CUSHION.default
