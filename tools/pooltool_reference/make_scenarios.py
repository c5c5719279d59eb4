"""Write the seeded scenario files for the pooltool differential tests and benchmark.

Plain Python + numpy; runs from any virtual environment (no pooltool needed):

    python tools/pooltool_reference/make_scenarios.py            # both files
    python tools/pooltool_reference/make_scenarios.py --seed 7   # (the default seed)

Writes, relative to the repository root:

* ``tests/data/diff_scenarios.jsonl``: ~300 small scenarios (2-4 balls, ids
  "cue", "1", "2", "3") mixing aimed shots, pots, cushion banks, rounded-jaw
  hits, spin/elevated strikes and no-strike scenarios with initial
  velocities/spins; half frictionless-elastic, half frictional-inelastic,
  cushion model always han-2005. Each line carries a "tags" list (ignored by
  the cuelearn reader) saying what the scenario was built to exercise; tags
  describe intent, not outcome (the pooltool reference output says what
  actually happened).
* ``bench/data/racked_200.jsonl``: 200 centre-ball break-style shots on a full
  16-ball rack (cue on the head spot, 15-ball triangle with its apex on the
  foot spot), V0 ~ U(0.5, 6) m/s, phi ~ U(0, 360) deg, frictional-inelastic +
  han-2005.

The format is the cuelearn ``simulate`` JSON-lines contract (see
``run_pooltool.py``). Table: pooltool's default 7-ft table (x in [0, W], y in
[0, L]); the pocket and jaw centres below are copied from pooltool 0.6.0's
``pt.Table.default()`` (see /work/shared/anchors/pool-7ft-geometry.json).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]

# --- table geometry (pooltool 0.6.0 default 7-ft table) ----------------------
W = 0.9906
L = 1.9812
R = 0.028575
MARGIN = R + 0.005  # ball centres at least this far from the cushion lines
MIN_SEP = 2 * R + 0.001  # ball centres at least this far apart
_C = 0.029486352775479032
POCKETS = {  # id -> (x, y) pocket centre
    "lb": (-_C, -_C),
    "lc": (-0.0685, 0.9906),
    "lt": (-_C, L + _C),
    "rb": (W + _C, -_C),
    "rc": (W + 0.0685, 0.9906),
    "rt": (W + _C, L + _C),
}
_J1, _J2 = 0.09100172278778171, 0.02095  # corner jaw: centre offset, radius
_S1, _S2 = 0.91508373076875, 0.00795  # side jaw: y of the lower side jaws, radius
JAWS = {  # circular cushion id -> (x, y, radius)
    "1t": (_J1, -_J2, _J2),
    "2t": (-_J2, _J1, _J2),
    "4t": (-_S2, _S1, _S2),
    "5t": (-_S2, L - _S1, _S2),
    "7t": (-_J2, L - _J1, _J2),
    "8t": (_J1, L + _J2, _J2),
    "10t": (W - _J1, L + _J2, _J2),
    "11t": (W + _J2, L - _J1, _J2),
    "13t": (W + _S2, L - _S1, _S2),
    "14t": (W + _S2, _S1, _S2),
    "16t": (W + _J2, _J1, _J2),
    "17t": (W - _J1, -_J2, _J2),
}
BALL_IDS = ["cue", "1", "2", "3"]


# --- helpers ------------------------------------------------------------------
def in_cloth(p, margin: float = MARGIN) -> bool:
    """True when a centre is at least `margin` inside all four cushion lines."""
    return margin <= p[0] <= W - margin and margin <= p[1] <= L - margin


def clear_of(p, others, sep: float = MIN_SEP) -> bool:
    return all(math.hypot(p[0] - q[0], p[1] - q[1]) >= sep for q in others)


def random_spot(rng, others, margin: float = MARGIN, tries: int = 10_000):
    """A uniform random centre inside the cloth, clear of `others`."""
    for _ in range(tries):
        p = (float(rng.uniform(margin, W - margin)), float(rng.uniform(margin, L - margin)))
        if clear_of(p, others):
            return p
    raise RuntimeError("could not place a ball")


def unit(dx: float, dy: float):
    n = math.hypot(dx, dy)
    return dx / n, dy / n


def angle_deg(dx: float, dy: float) -> float:
    return math.degrees(math.atan2(dy, dx)) % 360.0


def r6(v: float) -> float:
    return round(float(v), 6)


class Builder:
    """Accumulates diff scenarios with consistent ids, rounding and checks."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.items: list[dict] = []

    # strike parameters shared by all strike scenarios
    def strike(self, phi: float, tags: list[str], vmin: float = 0.5, vmax: float = 5.0) -> dict:
        rng = self.rng
        s = {"ball": "cue", "V0": r6(rng.uniform(vmin, vmax)), "phi": r6(phi % 360.0),
             "theta": 0.0, "a": 0.0, "b": 0.0}
        if rng.random() < 1 / 3:
            s["a"] = r6(rng.uniform(-0.5, 0.5))
            s["b"] = r6(rng.uniform(-0.5, 0.5))
            tags.append("spin")
        if rng.random() < 0.07:
            s["theta"] = r6(rng.uniform(0.0, 20.0))
            tags.append("elevated")
        return s

    def add(self, positions: list, strike: dict | None, tags: list[str],
            velocities: dict | None = None) -> None:
        pos = [(r6(x), r6(y)) for x, y in positions]
        for i, p in enumerate(pos):  # re-check after rounding
            assert in_cloth(p), p
            assert clear_of(p, pos[:i]), (p, pos[:i])
        balls = {}
        for bid, (x, y) in zip(BALL_IDS, pos):
            balls[bid] = {"x": x, "y": y}
            if velocities and bid in velocities:
                balls[bid].update({k: r6(v) for k, v in velocities[bid].items()})
        scn = {"id": f"d{len(self.items):03d}", "table": "pool-7ft", "models": None,
               "balls": balls}
        if strike is not None:
            scn["strike"] = strike
        scn["tags"] = sorted(set(tags + [f"{len(pos)}-balls"]))
        self.items.append(scn)


def n_balls(rng) -> int:
    return int(rng.choice([2, 3, 4], p=[0.4, 0.35, 0.25]))


# --- scenario families ----------------------------------------------------------
def aimed_shot(b: Builder) -> None:
    """Cue aimed at an object ball, often with a small cut offset."""
    rng = b.rng
    pos = [random_spot(rng, [])]
    for _ in range(n_balls(rng) - 1):
        pos.append(random_spot(rng, pos))
    target = pos[int(rng.integers(1, len(pos)))]
    dx, dy = target[0] - pos[0][0], target[1] - pos[0][1]
    d = math.hypot(dx, dy)
    tags = ["aimed"]
    offset = 0.0
    if rng.random() < 0.7:  # cut: aim off-centre, still hitting (|offset| < asin(2R/d))
        offset = math.degrees(math.asin(min(1.0, 2 * R / d))) * float(rng.uniform(-0.85, 0.85))
        tags.append("cut")
    b.add(pos, b.strike(angle_deg(dx, dy) + offset, tags), tags)


def random_phi_shot(b: Builder) -> None:
    """Uniform random direction: mostly cushion rebounds, sometimes a hit."""
    rng = b.rng
    pos = [random_spot(rng, [])]
    for _ in range(n_balls(rng) - 1):
        pos.append(random_spot(rng, pos))
    tags = ["random-phi", "cushion"]
    b.add(pos, b.strike(float(rng.uniform(0, 360)), tags, vmin=1.0), tags)


def pot_shot(b: Builder) -> None:
    """Object ball "1" near a pocket, cue lined up on the ghost ball (cut < 40 deg)."""
    rng = b.rng
    for _ in range(10_000):
        pid = str(rng.choice(list(POCKETS)))
        px, py = POCKETS[pid]
        side = pid.endswith("c")
        # object ball 8-45 cm from the pocket, on the table side of it
        dist = float(rng.uniform(0.08, 0.45))
        if side:  # approach within 35 deg of the side-pocket normal
            ang = float(rng.uniform(-35, 35))
            base = 0.0 if pid == "lc" else 180.0
        else:
            ang = float(rng.uniform(15, 75))
            base = {"lb": 0.0, "rb": 90.0, "rt": 180.0, "lt": 270.0}[pid]
        a = math.radians(base + ang)
        obj = (px + dist * math.cos(a), py + dist * math.sin(a))
        if not in_cloth(obj):
            continue
        ux, uy = unit(px - obj[0], py - obj[1])  # object ball -> pocket
        ghost = (obj[0] - 2 * R * ux, obj[1] - 2 * R * uy)
        cut = math.radians(float(rng.uniform(-40, 40)))
        cx, cy = ux * math.cos(cut) - uy * math.sin(cut), ux * math.sin(cut) + uy * math.cos(cut)
        cd = float(rng.uniform(0.15, 0.9))
        cue = (ghost[0] - cd * cx, ghost[1] - cd * cy)
        if not (in_cloth(cue) and clear_of(cue, [obj])):
            continue
        break
    else:
        raise RuntimeError("no pot layout")
    pos = [cue, obj]
    for _ in range(n_balls(rng) - 2):
        pos.append(random_spot(rng, pos))
    tags = ["pot", f"pot-{pid}"]
    phi = angle_deg(ghost[0] - cue[0], ghost[1] - cue[1]) + float(rng.normal(0, 0.3))
    b.add(pos, b.strike(phi, tags, vmin=1.0), tags)


def bank_shot(b: Builder) -> None:
    """Cue sent into a cushion at a chosen incidence angle (one- or two-rail)."""
    rng = b.rng
    pos = [random_spot(rng, [])]
    for _ in range(n_balls(rng) - 1):
        pos.append(random_spot(rng, pos))
    # aim at a random point on one of the four cushion lines
    side = int(rng.integers(4))
    t = float(rng.uniform(0.15, 0.85))
    pt = [(0.0, t * L), (W, t * L), (t * W, 0.0), (t * W, L)][side]
    tags = ["bank", "cushion"]
    b.add(pos, b.strike(angle_deg(pt[0] - pos[0][0], pt[1] - pos[0][1]), tags), tags)


def jaw_shot(b: Builder) -> None:
    """Cue aimed (with a lateral offset) at a rounded pocket jaw."""
    rng = b.rng
    for _ in range(10_000):
        jid = str(rng.choice(list(JAWS)))
        jx, jy, jr = JAWS[jid]
        # start 20-60 cm away, coming from the table interior
        a = math.radians(float(rng.uniform(0, 360)))
        dist = float(rng.uniform(0.2, 0.6))
        cue = (jx + dist * math.cos(a), jy + dist * math.sin(a))
        if not in_cloth(cue):
            continue
        ux, uy = unit(jx - cue[0], jy - cue[1])
        off = float(rng.uniform(-0.7, 0.7)) * (R + jr)  # impact parameter
        aim = (jx - off * uy, jy + off * ux)
        break
    else:
        raise RuntimeError("no jaw layout")
    pos = [cue]
    for _ in range(n_balls(rng) - 1):
        pos.append(random_spot(rng, pos))
    tags = ["jaw", f"jaw-{jid}", "cushion"]
    b.add(pos, b.strike(angle_deg(aim[0] - cue[0], aim[1] - cue[1]), tags), tags)


def free_motion(b: Builder) -> None:
    """No strike: 1-2 balls start with velocity and/or spin (SLIDING)."""
    rng = b.rng
    nb = n_balls(rng)
    pos = [random_spot(rng, [])]
    for _ in range(nb - 1):
        pos.append(random_spot(rng, pos))
    tags = ["no-strike", "initial-velocity"]
    vel = {}
    movers = ["cue"] if rng.random() < 0.6 else ["cue", BALL_IDS[int(rng.integers(1, nb))]]
    for bid in movers:
        spec = {}
        if rng.random() < 0.08:  # spin-only ball (pure z spin: slides 0 s, then spins down)
            spec = {"vx": 0.0, "vy": 0.0, "wx": 0.0, "wy": 0.0, "wz": float(rng.uniform(-60, 60))}
            tags.append("spin-only")
        else:
            i = BALL_IDS.index(bid)
            if bid != "cue" or rng.random() < 0.5:  # aim at another ball
                j = int(rng.choice([k for k in range(nb) if k != i]))
                ux, uy = unit(pos[j][0] - pos[i][0], pos[j][1] - pos[i][1])
            else:
                a = float(rng.uniform(0, 2 * math.pi))
                ux, uy = math.cos(a), math.sin(a)
            sp = float(rng.uniform(0.3, 3.0))
            spec = {"vx": sp * ux, "vy": sp * uy, "wx": 0.0, "wy": 0.0, "wz": 0.0}
            if rng.random() < 0.6:
                spec.update(wx=float(rng.uniform(-60, 60)), wy=float(rng.uniform(-60, 60)),
                            wz=float(rng.uniform(-40, 40)))
                tags.append("spin")
        vel[bid] = spec
    b.add(pos, None, tags, velocities=vel)


def rolling_pot(b: Builder) -> None:
    """No strike: object ball "1" already rolling (v = R w) straight at a pocket."""
    rng = b.rng
    for _ in range(10_000):
        pid = str(rng.choice(list(POCKETS)))
        px, py = POCKETS[pid]
        obj = random_spot(rng, [])
        if math.hypot(obj[0] - px, obj[1] - py) > 0.8:
            continue
        if pid.endswith("c") and abs(obj[1] - py) > 0.5 * abs(obj[0] - px):
            continue  # side pocket only from a steep enough angle
        break
    ux, uy = unit(px - obj[0], py - obj[1])
    sp = float(rng.uniform(0.5, 2.0))
    cue = random_spot(rng, [obj])
    pos = [cue, obj]
    for _ in range(n_balls(rng) - 2):
        pos.append(random_spot(rng, pos))
    # rolling: w = (z x v) / R  ->  wx = -vy / R, wy = vx / R
    spec = {"vx": sp * ux, "vy": sp * uy, "wx": -sp * uy / R, "wy": sp * ux / R, "wz": 0.0}
    b.add(pos, None, ["no-strike", "initial-velocity", "pot", f"pot-{pid}", "rolling-start"],
          velocities={"1": spec})


def make_diff(seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    b = Builder(rng)
    plan = (
        [aimed_shot] * 80 + [pot_shot] * 75 + [random_phi_shot] * 40 + [bank_shot] * 30
        + [jaw_shot] * 20 + [free_motion] * 40 + [rolling_pot] * 15
    )
    order = rng.permutation(len(plan))
    for k in order:
        plan[int(k)](b)
    # exactly half of each model, assigned at random
    models = np.array(["frictionless-elastic", "frictional-inelastic"] * (len(b.items) // 2 + 1))
    models = rng.permutation(models[: len(b.items)])
    for scn, m in zip(b.items, models):
        scn["models"] = {"ball_ball": str(m), "cushion": "han-2005"}
    return b.items


def rack_positions() -> list[tuple[str, float, float]]:
    """Cue on the head spot, 15 balls racked with the apex on the foot spot."""
    d = 2 * R + 2e-6
    dy = d * math.sqrt(3) / 2
    out = [("cue", W / 2, L / 4)]
    n = 1
    for row in range(5):
        for j in range(row + 1):
            out.append((str(n), W / 2 + (j - row / 2) * d, 3 * L / 4 + row * dy))
            n += 1
    return out


def make_racked(seed: int, n: int = 200) -> list[dict]:
    rng = np.random.default_rng(seed + 1000)
    balls = {bid: {"x": x, "y": y} for bid, x, y in rack_positions()}
    out = []
    for i in range(n):
        out.append({
            "id": f"r{i:03d}", "table": "pool-7ft",
            "models": {"ball_ball": "frictional-inelastic", "cushion": "han-2005"},
            "balls": balls,
            "strike": {"ball": "cue", "V0": r6(rng.uniform(0.5, 6.0)),
                       "phi": r6(rng.uniform(0.0, 360.0)), "theta": 0.0, "a": 0.0, "b": 0.0},
        })
    return out


def write_jsonl(path: Path, items: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        for it in items:
            f.write(json.dumps(it) + "\n")
    print(f"wrote {len(items)} scenarios to {path}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write the seeded pooltool-reference scenarios.")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--root", type=Path, default=REPO, help="repository root to write under")
    args = ap.parse_args(argv)
    diff = make_diff(args.seed)
    write_jsonl(args.root / "tests/data/diff_scenarios.jsonl", diff)
    write_jsonl(args.root / "bench/data/racked_200.jsonl", make_racked(args.seed))
    tags: dict[str, int] = {}
    for s in diff:
        for t in s["tags"]:
            tags[t] = tags.get(t, 0) + 1
    print("diff tags:", {k: v for k, v in sorted(tags.items())
                         if not k.startswith(("pot-", "jaw-"))})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
