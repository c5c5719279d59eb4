"""The online learner (issue 22 item 5, issue 19's "learns with the wrong sign"):
``agents.network.online.OnlineLearning``, the scheme of the browser game's
learner (``play.learner.LearnerStore``) and of a learning player node.

By behaviour: a person's scoring shot, once learned, is preferred more on the
state it was played in (a learner that steps the wrong way prefers it less);
over a few hundred online shots the right-sign learner's updates are kept
and its pot rate on held-out layouts does not fall, while a wrong-sign
learner's updates are all refused by the held-out gate and its weights stay
where they started. The shipped taught network is the learner (it is what
``cuelearn play`` starts from).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cuelearn.agents import Transition, load_player
from cuelearn.agents.loader import SHIPPED
from cuelearn.agents.network.online import HeldOutGate, OnlineConfig, OnlineLearning, paired_interval
from cuelearn.encodings import balls_from_arrays, encode_shots
from cuelearn.game import PoolGame, random_layout

TAUGHT = str(SHIPPED / "taught")


def _learner(seed: int = 0, **config) -> OnlineLearning:
    player = load_player(TAUGHT, learn=True, seed=seed)
    return OnlineLearning(player, OnlineConfig(**config))


def _probabilities(player, balls) -> np.ndarray:
    """The scorer's softmax over the candidates of one table."""
    X, mask, *_ = player.features([balls])
    logits, _, _ = player.learner.outputs(X, mask)
    z = logits[0] - logits[0][mask[0]].max()
    p = np.where(mask[0], np.exp(z), 0.0)
    return p / p.sum()


def _a_scoring_shot_it_does_not_prefer(player):
    """A layout, and a shot a person could play on it that pots a red: the
    ghost-ball shot of a candidate the network ranks below its first choice,
    checked by playing it. Returns (obs, balls, power, angle, reward, candidate)."""
    from cuelearn.encodings import ObservationEncoding
    from cuelearn.physics import get_table

    table = get_table(player.table)
    enc = ObservationEncoding(player.observation, table)
    for seed in range(200):
        lay = random_layout(seed, player.table, n_reds=6)
        game = PoolGame(player.table, lay)
        st = game.state
        balls = balls_from_arrays(st.pos[None], st.motion[None], table)[0]
        X, mask, phi, *_ = player.features([balls])
        logits, dphi, power = player.learner.outputs(X, mask)
        order = np.argsort(-logits[0])
        for c in order[1:4]:
            if not mask[0, c]:
                continue
            angle, pw = float(phi[0, c] + dphi[0, c]) % (2 * math.pi), float(power[0, c])
            g = PoolGame(player.table, lay)
            if g.play(pw, angle).reward > 0:
                obs = enc.encode_batch(st.pos[None], st.motion[None])[0]
                return obs, balls, pw, angle, 1.0, int(c)
    raise AssertionError("no layout with a scoring second choice")  # pragma: no cover


@pytest.mark.parametrize("wrong_sign", [False, True])
def test_a_persons_scoring_shot_learned_is_preferred_more_on_its_state(tmp_path, wrong_sign):
    """Through the server's own path (``LearnerStore.learn``, ``by="human"``):
    the candidate the person scored with gets a higher probability on that
    state. One shot moves the network little (conservative steps, rehearsal
    replayed beside it), so the shot is learned 3 times; the probability of
    that candidate rises (right sign) or falls (a learner stepping up its
    loss, as issue 19's planted bug did)."""
    from cuelearn.play.learner import LearnerStore

    store = LearnerStore(tmp_path / "learner", TAUGHT, online=OnlineConfig(batch_shots=100, rehearsal=500))
    try:
        p = store.player
        if wrong_sign:
            p.learner.step_scale = -p.learner.step_scale
        obs, balls, power, angle, reward, c = _a_scoring_shot_it_does_not_prefer(p)
        before = _probabilities(p, balls)[c]
        action = encode_shots([power], [angle], p.action)[0]
        for _ in range(3):
            store.learn(obs, action, reward, balls, by="human")
        after = _probabilities(p, balls)[c]
        assert store.counts["human"] == 3
        if wrong_sign:
            assert after < before
        else:
            assert after > before, (before, after)
    finally:
        store.close()
