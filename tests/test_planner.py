"""The shot planner (agents/planner) and the execution noise (agents/noise).

Constructed shots are built around one pocket: the red a little way from it
on the line the planner would pot it along, the white at a given cut angle
behind the ghost ball. Everything is played through the game (PoolGame), so
the physics, not the planner's own simulation, says whether it worked.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cuelearn.agents.noise import SIGMA_PHI, SIGMA_TIP, SIGMA_V, ExecutionNoise, reflect01
from cuelearn.agents import load_player
from cuelearn.agents.rule_players import ExpertPlayer
from cuelearn.agents.rng import generator_for
from cuelearn.encodings import Balls, balls_from_state, decode_actions
from cuelearn.agents.planner import PlannerConfig, PlannerPlayer
from cuelearn.agents.planner import geometry as geo
from cuelearn.agents.planner.search import table_model
from cuelearn.experiments.evaluate import evaluate_player
from cuelearn.game import PoolGame
from cuelearn.game.layout import Layout, random_layout
from cuelearn.physics import get_table

TABLE = get_table("pool-7ft")
R = 0.028575
W, L = TABLE.width, TABLE.length
POCKETS = TABLE.pocket_ids  # lb, lc, lt, rb, rc, rt


def balls_of(layout: Layout) -> Balls:
    return balls_from_state(layout.to_state(), TABLE)


def play_plan(player, layouts, rng=None):
    """Plan every layout in one batch, play each planned shot in its own game
    (noiselessly: the intended strike) and return the plan and the outcomes."""
    balls = [balls_of(lay) for lay in layouts]
    plan = player.plan(balls, np.random.default_rng(0) if rng is None else rng)
    outs = []
    for i, lay in enumerate(layouts):
        game = PoolGame(layout=lay)
        outs.append(game.play(plan.power[i], plan.angle[i], plan.theta[i], plan.a[i], plan.b[i]))
    return plan, outs


def constructed(pocket: str, cut_deg: float, red_dist: float = 0.3, white_dist: float = 0.55) -> Layout:
    """The red ``red_dist`` m from the pocket's mouth on the line to its centre
    (corners: along the diagonal; middles: straight across), the white
    ``white_dist`` m behind the ghost ball at ``cut_deg`` (sign: side)."""
    k = POCKETS.index(pocket)
    q = TABLE.pockets[k, :2]
    if pocket in ("lc", "rc"):
        inward = np.array([1.0, 0.0]) if pocket == "lc" else np.array([-1.0, 0.0])
        mouth = np.array([0.0 if pocket == "lc" else W, L / 2])
    else:
        inward = np.array([1.0 if pocket[0] == "l" else -1.0, 1.0 if pocket[1] == "b" else -1.0]) / math.sqrt(2)
        mouth = np.array([0.0 if pocket[0] == "l" else W, 0.0 if pocket[1] == "b" else L])
    red = mouth + (red_dist + R) * inward
    aim = math.atan2(q[1] - red[1], q[0] - red[0])
    ghost = red - 2 * R * np.array([math.cos(aim), math.sin(aim)])
    d = aim + math.radians(cut_deg)
    white = ghost - white_dist * np.array([math.cos(d), math.sin(d)])
    assert R < white[0] < W - R and R < white[1] < L - R, "constructed white off the cloth"
    return Layout("pool-7ft", {"white": tuple(white), "r1": tuple(red)})


SHOTS = [(p, c) for p in ("lb", "rt", "lc", "rc") for c in (0.0, 30.0, -30.0, 60.0, -60.0)]


@pytest.fixture(scope="module")
def noiseless():
    return PlannerPlayer(PlannerConfig(rank=0.0))


def test_constructed_pots_at_rank_0(noiseless):
    # straight in, 30 and 60 degree cuts to either side, two corners and both
    # middle pockets, and a red on a rail sent along it into the corner, where
    # the pocket centre lies behind the jaw (the physics pots that red only
    # when it is aimed off the centre, along the rail)
    layouts = [constructed(p, c) for p, c in SHOTS]
    rail = Layout("pool-7ft", {"white": (R + 0.001, 1.0), "r1": (R + 0.001, 0.5)})
    layouts.append(rail)
    plan, outs = play_plan(noiseless, layouts)
    for (pocket, cut), out in zip(SHOTS + [("lb", "rail")], outs):
        assert out.potted.get("r1") == pocket, f"{pocket} cut {cut}: potted {out.potted}, first hit {out.first_hit}"
        assert not out.white_potted


def test_aim_is_not_the_pocket_centre_for_the_rail_shot():
    # the geometry's window for a red on the rail runs along the rail, not at
    # the pocket centre (which lies behind the jaw seen from there)
    m = table_model("pool-7ft")
    x, y = R + 0.001, 0.5
    lo, hi, _ = geo.window_one(x, y, 0, TABLE.pockets, m.plines, m.npl, m.pcirc, m.npc, 0.8 * R, 15, 6)
    centre = math.atan2(TABLE.pockets[0, 1] - y, TABLE.pockets[0, 0] - x)
    assert hi >= lo
    assert not lo <= centre <= hi


def test_geometric_windows_mostly_pot_in_the_physics():
    # Directions inside a geometric window pot the red in the physics (a lone
    # red launched along it at 1.5 m/s): reds within 0.9 m of the pocket (a
    # longer path along a rail can drop into the side pocket it passes), the
    # inner three quarters of each window. Measured 95.7% of 511 directions;
    # with the jaw lines left out of the geometry, 76%. The windows are the
    # planner's first guess only: the simulated windows decide (the edges
    # use a ball radius of 0.8 R, since the physics pots balls that graze a jaw).
    m = table_model("pool-7ft")
    rng = np.random.default_rng(4)
    pts = np.column_stack([rng.uniform(R + 0.001, W - R - 0.001, 40), rng.uniform(R + 0.001, L - R - 0.001, 40)])
    pts[:8, 0] = R + 0.001  # some on the rails
    pts[8:16, 1] = L - R - 0.001
    win = np.zeros((40, 6, 3))
    geo.pocket_windows(pts, np.ones(40, bool), TABLE.pockets, m.plines, m.npl, m.pcirc, m.npc, 0.8 * R, win)
    rows = [(j, k, win[j, k, 0] + f * (win[j, k, 1] - win[j, k, 0])) for j in range(40) for k in range(6)
            if win[j, k, 1] >= win[j, k, 0] and math.hypot(*(TABLE.pockets[k, :2] - pts[j])) < 0.9
            for f in np.linspace(0.125, 0.875, 7)]
    assert len(rows) > 400
    from cuelearn.physics import SLIDING, BallState, simulate_batch

    n = len(rows)
    p = np.array([pts[j] for j, _, _ in rows])
    th = np.array([t for _, _, t in rows])
    st = BallState(("r",), p[:, None, :], 1.5 * np.stack([np.cos(th), np.sin(th)], 1)[:, None, :],
                   np.zeros((n, 1, 3)), np.full((n, 1), SLIDING), np.full((n, 1), -1))
    pk = simulate_batch(TABLE, st, None, -1, validate=False, t_max=20.0).state.pocket[:, 0]
    potted = pk == np.array([k for _, k, _ in rows])
    assert potted.mean() >= 0.90, potted.mean()


def test_throw_correction_sends_the_red_along_the_aim(noiseless):
    # a 45-degree cut from a metre: the cue angle the planner plays differs
    # from the ghost-ball angle (throw), and the red leaves along the aim
    pl = noiseless.planner
    from cuelearn.agents.planner.shots import ghost_angle

    lay = constructed("lb", 45.0, red_dist=0.9, white_dist=0.6)
    base = pl.table_arrays([balls_of(lay)])
    _, tab = pl.geometry(base)
    rows = pl.direct_candidates(base, tab, 6)
    rows = rows.take(np.flatnonzero(rows.pocket == 0))
    assert len(rows) == 1 and math.degrees(math.acos(rows.coscut[0])) > 40
    shots = pl.refine(base, pl.power_grid(rows, 3), 2)
    assert len(shots) == 3
    w, p = base[0][shots.tab, 0], base[0][shots.tab, 1]
    ghost, _ = ghost_angle(w, p, shots.aim)
    throw = np.degrees(np.abs(shots.phi - ghost))
    assert (throw > 0.03).all(), throw
    ang, _ = pl._open(w, p, shots.strikes())
    assert np.degrees(np.abs(ang - shots.aim)).max() < 0.02


def blocked_layouts():
    # r1: an easy straight pot into lb, but r2 sits on the white's path to it;
    # r3: a fair pot into rt, open.
    a = constructed("lb", 0.0, red_dist=0.25, white_dist=0.7)
    w, r1 = np.array(a.balls["white"]), np.array(a.balls["r1"])
    on_white_path = w + 0.5 * (r1 - w)
    b = constructed("lb", 0.0, red_dist=0.45, white_dist=0.6)
    w2, r1b = np.array(b.balls["white"]), np.array(b.balls["r1"])
    q = TABLE.pockets[0, :2]
    on_red_path = r1b + 0.5 * (q - r1b) + np.array([0.0, 0.0])
    open_red = (W - 0.3, L - 0.45)
    return [Layout("pool-7ft", {"white": tuple(w), "r1": tuple(r1), "r2": tuple(on_white_path), "r3": open_red}),
            Layout("pool-7ft", {"white": tuple(w2), "r1": tuple(r1b), "r2": tuple(on_red_path), "r3": open_red})]


def test_a_blocked_shot_is_not_played(noiseless):
    layouts = blocked_layouts()
    plan, outs = play_plan(noiseless, layouts)
    for i, (lay, out) in enumerate(zip(layouts, outs)):
        chosen = (plan.red[i], plan.pocket[i])
        assert chosen != (0, 0), f"layout {i}: played r1 into lb through a ball"
        # what it plays instead is what happens: its red is the first ball hit, and goes in
        assert out.first_hit == f"r{plan.red[i] + 1}"
        assert out.potted, f"layout {i}: nothing potted ({chosen})"


def test_the_geometry_marks_blocked_paths(noiseless):
    pl = noiseless.planner
    for lay in blocked_layouts():
        base = pl.table_arrays([balls_of(lay)])
        _, tab = pl.geometry(base)
        assert tab[0, 0, 0, geo.C_CLEAR] == 0.0 and tab[0, 0, 0, geo.C_PROB] == 0.0
        assert tab[0, 2].max(axis=0)[geo.C_PROB] > 0.3  # r3 stays open


def test_teacher_skips_blocked_shots_too(noiseless):
    layouts = blocked_layouts()
    actions = noiseless.teach([balls_of(lay) for lay in layouts])
    plan = noiseless.last_teach_plan
    power, angle = decode_actions(actions, "vector")
    for i, (lay, p, a) in enumerate(zip(layouts, power, angle)):
        assert (plan.red[i], plan.pocket[i]) != (0, 0)
        out = PoolGame(layout=lay).play(p, a)
        assert out.first_hit == f"r{plan.red[i] + 1}"


@pytest.mark.parametrize("spot, white", [
    ((0.5, R + 0.001), None), ((R + 0.001, 1.3), None), ((W - R - 0.001, 0.4), None), ((0.3, L - R - 0.001), None),
    # the white on the same rail: a ghost ball beyond the cushion would be in reach of a grazing cue angle
    ((0.5, R + 0.01), (0.1, R + 0.005)), ((W - R - 0.012, 1.5), (W - R - 0.004, 1.9)),
])
def test_a_red_tight_on_a_cushion_gets_a_legal_hit(noiseless, spot, white):
    # one red on the table, touching-close to a cushion
    if white is None:
        white = (W / 2, L / 2 + (0.3 if spot[1] < L / 2 else -0.3))
    lay = Layout("pool-7ft", {"white": white, "r1": spot})
    plan, (out,) = play_plan(noiseless, [lay])
    assert out.first_hit == "r1"
    # the geometry proposes no ghost ball the white cannot reach (beyond the cushion)
    _, tab = noiseless.planner.geometry(noiseless.planner.table_arrays([balls_of(lay)]))
    for k in range(6):
        o = tab[0, 0, k]
        if o[geo.C_PROB] > 0:
            g = np.array(spot) - 2 * R * np.array([math.cos(o[geo.C_AIM]), math.sin(o[geo.C_AIM])])
            assert R - 1e-6 <= g[0] <= W - R + 1e-6 and R - 1e-6 <= g[1] <= L - R + 1e-6
    # and its teacher mode too
    p, a = decode_actions(noiseless.teach([balls_of(lay)]), "vector")
    assert PoolGame(layout=lay).play(p[0], a[0]).first_hit == "r1"


def random_balls(seeds):
    return [balls_of(random_layout(s, TABLE)) for s in seeds]


def test_same_seed_same_decisions():
    player = PlannerPlayer(rank=1.0, candidates=4, powers=3, finalists=3, noise_samples=4, noise_rounds=2)
    balls = random_balls([11, 12, 13])
    obs = np.zeros((3, 75))
    a1 = player.act(obs, balls, np.random.default_rng(5))
    s1 = player.last_plan.score.copy()
    a2 = player.act(obs, balls, np.random.default_rng(5))
    np.testing.assert_array_equal(a1, a2)
    np.testing.assert_array_equal(s1, player.last_plan.score)  # the noise samples were the same too
    # one generator per table: a table's decision does not depend on the others in its batch
    gens = lambda: [np.random.default_rng(100 + i) for i in range(3)]  # noqa: E731
    both = player.execute(balls, gens())
    alone = player.execute(balls[1:2], gens()[1:2])
    for f in ("power", "angle", "theta", "a", "b"):
        assert getattr(both, f)[1] == getattr(alone, f)[0]
    # and a different seed plays (slightly) different shots
    a3 = player.act(obs, balls, np.random.default_rng(6))
    assert not np.array_equal(a1, a3)


def _balls(white, reds):
    on = np.array([r is not None for r in reds])
    xy = np.array([r if r is not None else (0.0, 0.0) for r in reds], dtype=np.float64)
    return Balls(np.array(white, dtype=np.float64), xy, on, TABLE.width, TABLE.length)


def test_a_tables_shot_does_not_depend_on_the_tables_beside_it():
    """A position met in a ladder frame (planner:rank=1 v random, seed 0, frame 28): planned
    beside a table whose reds are far from their pockets, it was planned differently (the lone-red
    window simulations of the whole batch were stopped at the batch's longest time, so a red of
    this table counted a drop into its pocket it makes only later). Planned alone and beside
    that table, its shot must be the same, with the same generator."""
    here = _balls([0.514379, 1.028056], [
        [0.262241, 0.033197], [0.401909, 1.539763], [0.533313, 1.541094], [0.281968, 1.555299],
        [0.476463, 1.563517], [0.634197, 1.540022], None, [0.437723, 1.683494], [0.524959, 1.631932],
        [0.650202, 1.648634], [0.620389, 0.123793], [0.594783, 1.69433], None, [0.626646, 1.741786], None])
    beside = _balls([0.722168, 1.666606], [
        [0.45088, 0.177197], [0.393305, 1.551206], None, None, None, None, None, None, None,
        [0.82487, 1.636791], None, None, [0.55361, 1.878888], None, [0.366309, 0.037001]])
    player = load_player("planner:rank=1")
    alone = player.plan([here], [np.random.default_rng(7)])
    both = player.plan([here, beside], [np.random.default_rng(7), np.random.default_rng(8)])
    for f in ("power", "angle"):
        assert getattr(both, f)[0] == getattr(alone, f)[0], f


@pytest.mark.parametrize("bad, message", [
    ({"rank": -1}, "rank must have a value >= 0 and <= 1000"),
    ({"rank": float("nan")}, "rank must be a finite number"),
    ({"colour": "red"}, "unknown planner setting 'colour'"),
    ({"noise_samples": 0}, "noise_samples must have a value >= 1"),
    ({"spin": "maybe"}, "spin: expected true or false"),
    ({"candidates": "lots"}, "candidates: expected an integer"),
    ({"max_cut_deg": 95}, "max_cut_deg must have a value > 0 and <= 89.999"),
    ({"min_speed": 5.8}, "need 0 < min_speed < max_shot_speed <= max_speed"),
])
def test_bad_settings_are_one_clear_sentence(bad, message):
    with pytest.raises(ValueError) as e:
        PlannerConfig.from_mapping(bad)
    text = str(e.value)
    assert message in text
    assert text.count(". ") == 0 and "\n" not in text
    if "colour" not in bad:
        with pytest.raises(ValueError):
            PlannerPlayer(**{k: v for k, v in bad.items()})


def test_spec_values_convert_and_every_setting_has_help():
    cfg = PlannerConfig.from_mapping({"rank": "2", "spin": "true", "noise_samples": "6", "table": "pool-9ft"})
    assert cfg.rank == 2.0 and cfg.spin is True and cfg.noise_samples == 6 and cfg.table == "pool-9ft"
    helps = PlannerConfig.help()
    assert set(helps) == set(PlannerConfig.keys()) and all(len(h) > 10 for h in helps.values())
    with pytest.raises(ValueError, match="vector"):
        PlannerPlayer(spin=True).act(np.zeros((1, 75)), random_balls([1]), np.random.default_rng(0))


def test_execution_noise_model():
    assert math.degrees(SIGMA_PHI) == pytest.approx(0.125) and SIGMA_V == 0.075
    n = ExecutionNoise(2.0)
    assert n.sigma_angle == pytest.approx(2 * SIGMA_PHI) and n.sigma_power == pytest.approx(2 * SIGMA_V / 6.0)
    assert SIGMA_TIP == pytest.approx(0.0005 / R) and n.sigmas()["theta"] == pytest.approx(0.2)
    rng = np.random.default_rng(1)
    B = 20000
    p, a, th, ta, tb = n.perturb(rng, np.full(B, 0.5), np.full(B, 1.0), np.full(B, 5.0), np.zeros(B), np.zeros(B))
    assert np.std(a) == pytest.approx(2 * SIGMA_PHI, rel=0.03)
    assert np.std(p * 6.0) == pytest.approx(2 * SIGMA_V, rel=0.03)
    assert np.std(ta) == pytest.approx(2 * SIGMA_TIP, rel=0.03)
    assert np.std(th) == pytest.approx(0.2, rel=0.03)
    # only what is given is perturbed; bounds hold
    p2, a2, th2, ta2, tb2 = ExecutionNoise(50.0).perturb(rng, np.full(B, 0.99), np.zeros(B), None, np.full(B, 0.9),
                                                        np.zeros(B))
    assert th2 is not None and (p2 <= 1).all() and (p2 >= 0).all() and (np.hypot(ta2, tb2) <= 0.95 + 1e-12).all()
    assert ExecutionNoise(1.0).perturb(rng, [0.5], [0.0])[2:] == (None, None, None)
    p0, a0 = ExecutionNoise(0.0).perturb(rng, [0.3], [1.0])[:2]
    assert p0[0] == pytest.approx(0.3) and a0[0] == pytest.approx(1.0)
    # one generator for the batch draws (k, B) at once: every row's power normal, then every row's angle normal
    # (the one layout, noise.standard_normals; tests/test_noise_model.py); one per row draws its row in turn
    g = np.random.default_rng(7)
    one = ExecutionNoise(1.0).perturb(np.random.default_rng(3), np.full(4, 0.5), np.zeros(4))
    z = np.random.default_rng(3).standard_normal((2, 4))
    np.testing.assert_array_equal(one[0], reflect01(0.5 + ExecutionNoise(1.0).sigma_power * z[0]))
    rows = ExecutionNoise(1.0).perturb([np.random.default_rng(3)] * 4, np.full(4, 0.5), np.zeros(4))
    np.testing.assert_array_equal(rows[0], reflect01(0.5 + ExecutionNoise(1.0).sigma_power * z.reshape(-1)[0::2]))
    assert generator_for(g, 3) is g and generator_for([g, g], 1) is g
    with pytest.raises(ValueError, match="finite number >= 0"):
        ExecutionNoise(-1.0)
    with pytest.raises(ValueError, match="one generator per table is needed: 2 tables, 1 generators"):
        ExecutionNoise(1.0).perturb([g], [0.5, 0.5], [0.0, 0.0])


def test_planner_at_rank_1_pots_far_more_than_the_expert_and_rank_8_less():
    # Held-out random layouts (the evaluation protocol), the first 8 shots of
    # 12 games per player: n = 96 shots each, the same layouts for all.
    #
    # Early shots, with many reds about, are the easiest of a game: measured
    # on these first 8 shots (seeds 3-5, 64 shots each) the paper's expert
    # potted 11-20%, the random player 28-34%, the planner 97-100% at rank 1
    # and 70-80% at rank 8; a player that never strikes pots none.
    #
    # Rank 1 must pot >= 60% and beat the expert by 40 points. A player that
    # pots 35% (above the random player's best) would need >= 58 of 96 where
    # it expects 34 (sd 4.7): z > 5, p < 1e-6 treating shots as independent;
    # shots of a game are correlated, but even counting each of the 12 games
    # as one all-or-nothing trial at 35%, 60% of games (>= 8 of 12) comes up
    # with p ~ 0.02, and a game is far from all-or-nothing.
    #
    # Rank 8 must pot at least 10 points less than rank 1. The measured gap
    # is 20-30 points; with 96 shots each the standard error of the
    # difference is about 0.047 at the worst (p = 0.75 vs 0.98), so the true
    # gap clears the margin by > 3 standard errors, while a player whose pot
    # rate did not fall with its rank (noise not applied, or not by rank)
    # would need a 10-point fluctuation, > 2 standard errors, and the shared
    # layouts make the two samples positively correlated, which shrinks that
    # chance further.
    kw = dict(games=12, seed=3, layouts="random", max_shots=8, num_envs=12)
    r1 = evaluate_player(PlannerPlayer(rank=1.0), **kw)
    r8 = evaluate_player(PlannerPlayer(rank=8.0), **kw)
    ex = evaluate_player(ExpertPlayer(rank=1.0), **kw)
    p1, p8, pe = (r.metrics["pot_rate"]["mean"] for r in (r1, r8, ex))
    assert r1.shots >= 90 and r8.shots >= 90
    assert p1 >= 0.60, p1
    assert p1 >= pe + 0.40, (p1, pe)
    assert p1 >= p8 + 0.10, (p1, p8)


class _FirstShotSoft(PlannerPlayer):
    """The noiseless planner, except that the first shot of every game is a
    touch of the white away from everything (power 0): that shot pots nothing,
    so the game's first visit ends at once."""

    def reset(self, tables=None):
        super().reset(tables)
        fresh = getattr(self, "_fresh", None)
        if tables is None or fresh is None:
            self._fresh = None  # every table fresh (sized at the first act)
        else:
            fresh[np.asarray(tables, dtype=np.int64)] = True

    def act(self, obs, balls, rng, tables=None):
        actions = np.array(super().act(obs, balls, rng, tables), dtype=np.float64)
        if self._fresh is None:
            self._fresh = np.ones(len(actions), dtype=bool)
        actions[self._fresh, 0] = 0.0  # power 0: no red can drop
        self._fresh[:] = False
        return actions


def test_visit_markers_count_the_visits_a_clear_took():
    """evaluate's human-scale markers on constructed play. The noiseless
    planner clears these 8 random layouts (3-8 reds; measured: all 8 in one
    visit) in its first visit; the same planner whose first shot is power 0
    must show no one-visit clear at all (the soft shot ends visit 1 whatever
    the table) and at least 2 visits a game, and it still clears most games
    in two visits (its run from the untouched table). The random player
    (12% of its shots pot) never runs a table."""
    kw = dict(games=8, seed=5, layouts="random", max_shots=40, num_envs=8)
    clean = evaluate_player(PlannerPlayer(rank=0.0), **kw).metrics
    soft = evaluate_player(_FirstShotSoft(rank=0.0), **kw).metrics
    rand = evaluate_player(load_player("random"), **kw).metrics
    assert clean["one_visit_clear_rate"]["mean"] >= 0.75, clean
    assert clean["visits_to_clear"]["mean"] <= 1.25
    assert soft["one_visit_clear_rate"]["mean"] == 0.0
    assert soft["visits_to_clear"]["mean"] >= 2.0
    assert soft["two_visit_clear_rate"]["mean"] >= 0.75, soft
    assert rand["one_visit_clear_rate"]["mean"] == 0.0 and rand["two_visit_clear_rate"]["mean"] == 0.0
    assert rand["visits_to_clear"]["mean"] > 5
