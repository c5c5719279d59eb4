"""Tests for cuelearn.physics.table (pooltool 0.6.0 table geometry)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cuelearn.physics.table import (
    DEFAULT_TABLE,
    TABLE_NAMES,
    Table,
    build_pocket_table,
    get_table,
)

DATA = Path(__file__).resolve().parent / "data"
ANCHOR_COPY = DATA / "pool-7ft-geometry.json"
ANCHOR_SHARED = (
    Path(__file__).resolve().parents[2] / "shared/anchors/pool-7ft-geometry.json"
)
TOL = 1e-12


@pytest.fixture(scope="module")
def anchor() -> dict:
    return json.loads(ANCHOR_COPY.read_text())


@pytest.fixture(params=TABLE_NAMES)
def table(request) -> Table:
    return get_table(request.param)


# --------------------------------------------------------------------- pool-7ft anchor


def test_anchor_copy_matches_shared():
    if not ANCHOR_SHARED.exists():
        pytest.skip(f"{ANCHOR_SHARED} not present")
    assert json.loads(ANCHOR_SHARED.read_text()) == json.loads(ANCHOR_COPY.read_text())


def test_7ft_dimensions(anchor):
    t = get_table("pool-7ft")
    assert t.name == "pool-7ft"
    assert abs(t.width - anchor["w"]) <= TOL
    assert abs(t.length - anchor["l"]) <= TOL
    assert abs(t.cushion_height - anchor["cushion_height"]) <= TOL
    for key, value in anchor["specs"].items():
        assert abs(t.specs[key] - value) <= TOL, key


def test_7ft_linear_cushions(anchor):
    t = get_table("pool-7ft")
    ref = anchor["linear_cushions"]
    assert t.linear_ids == tuple(seg["id"] for seg in ref)
    assert t.linear.shape == (len(ref), 8)
    for row, seg in zip(t.linear, ref):
        expected = [*seg["p1"][:2], *seg["p2"][:2], seg["lx"], seg["ly"], seg["l0"]]
        np.testing.assert_allclose(
            row[:7], expected, rtol=0, atol=TOL, err_msg=seg["id"]
        )
        assert row[7] == seg["direction"], seg["id"]
        assert seg["p1"][2] == seg["p2"][2]
        assert abs(seg["p1"][2] - t.cushion_height) <= TOL


def test_7ft_circular_cushions(anchor):
    t = get_table("pool-7ft")
    ref = anchor["circular_cushions"]
    assert t.circular_ids == tuple(c["id"] for c in ref)
    assert t.circular.shape == (len(ref), 3)
    for row, c in zip(t.circular, ref):
        expected = [*c["center"][:2], c["radius"]]
        np.testing.assert_allclose(row, expected, rtol=0, atol=TOL, err_msg=c["id"])
        assert abs(c["center"][2] - t.cushion_height) <= TOL


def test_7ft_pockets(anchor):
    t = get_table("pool-7ft")
    ref = anchor["pockets"]
    assert t.pocket_ids == tuple(p["id"] for p in ref)
    assert t.pockets.shape == (len(ref), 4)
    for row, p in zip(t.pockets, ref):
        expected = [*p["center"][:2], p["radius"], p["depth"]]
        np.testing.assert_allclose(row, expected, rtol=0, atol=TOL, err_msg=p["id"])


def test_7ft_matches_pooltool_bit_for_bit(anchor):
    # The construction keeps layout.py's floating-point evaluation order.
    t = get_table("pool-7ft")
    for row, seg in zip(t.linear, anchor["linear_cushions"]):
        assert list(row[:4]) == [*seg["p1"][:2], *seg["p2"][:2]], seg["id"]
        assert list(row[4:7]) == [seg["lx"], seg["ly"], seg["l0"]], seg["id"]


# ------------------------------------------- pool-9ft / snooker spot values (pooltool)
# Extracted from pooltool 0.6.0: Table.from_table_specs(PocketTableSpecs(l=2.54,
# w=1.27)) and Table.prebuilt(TableName.SNOOKER_GENERIC).

SPOT_LINEAR = {
    "pool-9ft": {
        "5": [-0.0508, 1.3321858533727005, -0.006961860911672622, 1.3376279182538835,
              -0.12413996110140721, 1.0, -1.338492163396652, 0],
        "11": [1.3208, 2.517750295573064, 1.2748310793217676, 2.46238046298917,
               -1.2045058219109621, 1.0, -0.9268390059930653, 1],
    },
    "snooker-12ft": {
        "3": [0.0, 0.09656555098187927, 0.0, 1.67125, 1.0, 0.0, -0.0, 1],
        "5": [-0.039369999999999995, 1.8097500000000002, -0.06350000000000001,
              1.8097500000000002, 0.0, 1.0, -1.8097500000000002, 0],
        "1": [0.019319862838483463, -0.039369999999999995, 0.031907706910181355,
              -0.026782155928302097, -1.0000000000000004, 1.0, 0.058689862838483466, 1],
        "11": [1.7858699999999998, 3.5251801371615166, 1.773282155928302,
               3.512592293089819, -1.0, 1.0, -1.7393101371615167, 1],
    },
}
SPOT_CIRCULAR = {
    "pool-9ft": {"4t": [-0.00795, 1.1944837307687501, 0.00795],
                 "10t": [1.1789982772122183, 2.56095, 0.02095]},
    "snooker-12ft": {"4t": [-0.0635, 1.67125, 0.0635],
                     "10t": [1.6499344490181205, 3.63594, 0.09144]},
}
SPOT_POCKETS = {
    "pool-9ft": {"lc": [-0.0685, 1.27, 0.0645, 0.08],
                 "rt": [1.299486352775479, 2.569486352775479, 0.062, 0.08]},
    "snooker-12ft": {"lc": [-0.02413, 1.77225, 0.042671999999999995, 0.08],
                     "rt": [1.7719558441227157, 3.569955844122716, 0.043, 0.08]},
}


@pytest.mark.parametrize("name", ["pool-9ft", "snooker-12ft"])
def test_spot_values_against_pooltool(name):
    t = get_table(name)
    for sid, expected in SPOT_LINEAR[name].items():
        row = t.linear[t.linear_ids.index(sid)]
        np.testing.assert_allclose(row, expected, rtol=0, atol=TOL, err_msg=sid)
    for cid, expected in SPOT_CIRCULAR[name].items():
        row = t.circular[t.circular_ids.index(cid)]
        np.testing.assert_allclose(row, expected, rtol=0, atol=TOL, err_msg=cid)
    for pid, expected in SPOT_POCKETS[name].items():
        np.testing.assert_allclose(
            t.pockets[t.pocket_index(pid)], expected, rtol=0, atol=TOL, err_msg=pid
        )


def test_dimensions_of_other_tables():
    t9 = get_table("pool-9ft")
    assert (t9.width, t9.length) == (1.27, 2.54)
    assert t9.cushion_height == get_table("pool-7ft").cushion_height
    sn = get_table("snooker-12ft")
    assert (sn.width, sn.length, sn.cushion_height) == (1.7465, 3.5445, 0.028)


# ------------------------------------------------------------- all tables: structure


def test_arrays_read_only_contiguous(table):
    for arr, ncols in ((table.linear, 8), (table.circular, 3), (table.pockets, 4)):
        assert arr.dtype == np.float64
        assert arr.ndim == 2 and arr.shape[1] == ncols
        assert arr.flags.c_contiguous
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0, 0] = 1.0
    assert table.linear.shape[0] == len(table.linear_ids) == 18
    assert table.circular.shape[0] == len(table.circular_ids) == 12
    assert table.pockets.shape[0] == len(table.pocket_ids) == 6
    assert np.all(np.isfinite(table.linear))
    assert np.all(np.isfinite(table.circular))
    assert np.all(np.isfinite(table.pockets))


def test_pockets_at_corners_and_sides(table):
    w, l = table.width, table.length
    p = {pid: table.pockets[table.pocket_index(pid)] for pid in table.pocket_ids}
    assert set(p) == {"lb", "lc", "lt", "rb", "rc", "rt"}
    corners = {"lb": (0, 0), "rb": (w, 0), "lt": (0, l), "rt": (w, l)}
    for pid, (cx, cy) in corners.items():
        x, y, r, depth = p[pid]
        # just behind the corner, on the diagonal, and the corner is inside the hole
        assert math.hypot(x - cx, y - cy) < r
        assert abs(abs(x - cx) - abs(y - cy)) < TOL
        assert (x <= 0 if cx == 0 else x >= w) and (y <= 0 if cy == 0 else y >= l)
        assert r > 0 and depth > 0
    for pid, side_x in (("lc", 0.0), ("rc", w)):
        x, y, r, depth = p[pid]
        assert abs(y - l / 2) < TOL
        assert (x < 0) if side_x == 0 else (x > w)
        # (pool-7ft's side pocket circle lies wholly behind the rail nose line: its
        # centre is 68.5 mm back with a 64.5 mm radius; it still opens into the
        # gap between the jaws, within the cushion width)
        assert abs(x - side_x) - r < table.specs["cushion_width"]
        assert r > 0 and depth > 0
    # left/right and bottom/top symmetry
    for a, b in (("lb", "rb"), ("lc", "rc"), ("lt", "rt")):
        assert abs(p[a][0] + p[b][0] - w) < TOL and abs(p[a][1] - p[b][1]) < TOL
    for a, b in (("lb", "lt"), ("rb", "rt")):
        assert abs(p[a][1] + p[b][1] - l) < TOL


def test_segments_within_bounds(table):
    w, l = table.width, table.length
    xs = table.linear[:, [0, 2]]
    ys = table.linear[:, [1, 3]]
    assert np.all((xs >= -0.2) & (xs <= w + 0.2))
    assert np.all((ys >= -0.2) & (ys <= l + 0.2))
    assert np.all(np.isin(table.linear[:, 7], (0.0, 1.0, 2.0)))
    c = table.circular
    assert np.all(c[:, 2] > 0)
    assert np.all((c[:, 0] >= -0.2) & (c[:, 0] <= w + 0.2))
    assert np.all((c[:, 1] >= -0.2) & (c[:, 1] <= l + 0.2))


def test_line_coefficients_consistent(table):
    for sid, (p1x, p1y, p2x, p2y, lx, ly, l0, _) in zip(table.linear_ids, table.linear):
        assert ly in (0.0, 1.0), sid
        if ly == 0.0:
            assert lx == 1.0 and p1x == p2x, sid
        for x, y in ((p1x, p1y), (p2x, p2y)):
            assert abs(lx * x + ly * y + l0) < 1e-12, sid


def test_boundary_is_closed(table):
    """Rails and jaw lines end tangent to the jaw circles; the other end of each jaw
    line sits on the back of the cushion, cushion_width behind the cloth edge."""
    w, l = table.width, table.length
    cw = table.specs["cushion_width"]
    c = table.circular
    touches = {cid: 0 for cid in table.circular_ids}
    for sid, row in zip(table.linear_ids, table.linear):
        for x, y in (row[0:2], row[2:4]):
            gap = np.hypot(c[:, 0] - x, c[:, 1] - y) - c[:, 2]
            hit = np.flatnonzero(np.abs(gap) < 1e-12)
            if hit.size:
                assert hit.size == 1, sid
                touches[table.circular_ids[hit[0]]] += 1
            else:
                on_back = min(
                    abs(x + cw), abs(x - w - cw), abs(y + cw), abs(y - l - cw)
                )
                assert on_back < 1e-12, (sid, x, y)
    # each jaw circle joins one rail end to one jaw line
    assert all(n == 2 for n in touches.values()), touches


def _segment_enters_open_rect(p, q, x0, y0, x1, y1, eps=1e-9) -> bool:
    """Liang-Barsky clip of segment p-q against the rectangle shrunk by eps."""
    x0, y0, x1, y1 = x0 + eps, y0 + eps, x1 - eps, y1 - eps
    t0, t1 = 0.0, 1.0
    dx, dy = q[0] - p[0], q[1] - p[1]
    edges = ((-dx, p[0] - x0), (dx, x1 - p[0]), (-dy, p[1] - y0), (dy, y1 - p[1]))
    for pk, qk in edges:
        if pk == 0:
            if qk < 0:
                return False
        else:
            t = qk / pk
            if pk < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
            if t0 > t1:
                return False
    return True


def test_cloth_inside_cushions(table):
    w, l = table.width, table.length
    for sid, row in zip(table.linear_ids, table.linear):
        assert not _segment_enters_open_rect(row[0:2], row[2:4], 0, 0, w, l), sid
    for cid, (cx, cy, r) in zip(table.circular_ids, table.circular):
        # distance from the jaw circle's centre to the cloth rectangle
        dx = max(0.0 - cx, 0.0, cx - w)
        dy = max(0.0 - cy, 0.0, cy - l)
        assert math.hypot(dx, dy) >= r - 1e-12, cid
    # rails lie on the cloth edges and are hit from the cloth side
    rails = {"3": ("x", 0.0), "6": ("x", 0.0), "15": ("x", w), "12": ("x", w),
             "18": ("y", 0.0), "9": ("y", l)}
    for sid, (axis, value) in rails.items():
        row = table.linear[table.linear_ids.index(sid)]
        p1x, p1y, p2x, p2y, lx, ly, l0, direction = row
        a, b = (p1x, p2x) if axis == "x" else (p1y, p2y)
        assert a == value and b == value, sid
        f_centre = lx * w / 2 + ly * l / 2 + l0
        assert direction == (1.0 if f_centre > 0 else 0.0), sid


def test_jaws_face_pocket_mouths(table):
    w, l = table.width, table.length
    mouths = {"1": (0, 0), "2": (0, 0), "7": (0, l), "8": (0, l), "10": (w, l),
              "11": (w, l), "16": (w, 0), "17": (w, 0), "4": (0, l / 2),
              "5": (0, l / 2), "13": (w, l / 2), "14": (w, l / 2)}
    for sid, (x, y) in mouths.items():
        _, _, _, _, lx, ly, l0, direction = table.linear[table.linear_ids.index(sid)]
        f = lx * x + ly * y + l0
        assert direction == (1.0 if f > 0 else 0.0), sid


# ----------------------------------------------------------------------- API details


def test_get_table_default_and_cache():
    assert DEFAULT_TABLE == "pool-7ft"
    assert TABLE_NAMES == ("pool-7ft", "pool-9ft", "snooker-12ft")
    assert get_table() is get_table("pool-7ft")
    assert get_table("snooker-12ft") is get_table("snooker-12ft")
    assert hash(get_table()) == hash(get_table("pool-7ft"))


def test_unknown_table():
    with pytest.raises(ValueError) as exc:
        get_table("x")
    assert str(exc.value) == (
        "unknown table 'x'; known tables: pool-7ft, pool-9ft, snooker-12ft"
    )


def test_pocket_index(table):
    for i, pid in enumerate(table.pocket_ids):
        assert table.pocket_index(pid) == i
    with pytest.raises(ValueError):
        table.pocket_index("nope")


def test_on_cloth(table):
    R = 0.028575
    w, l = table.width, table.length
    assert table.on_cloth(w / 2, l / 2, R)
    assert table.on_cloth(R, R, R)
    assert table.on_cloth(w - R, l - R, R)
    assert not table.on_cloth(R - 1e-9, l / 2, R)
    assert not table.on_cloth(w / 2, l - R + 1e-9, R)
    assert not table.on_cloth(-0.1, -0.1, R)


def test_build_pocket_table_rebuilds_and_validates():
    t7 = get_table("pool-7ft")
    again = build_pocket_table("pool-7ft", dict(t7.specs))
    assert again == t7 and again is not t7
    assert np.array_equal(again.linear, t7.linear)
    bigger = build_pocket_table("custom", {**t7.specs, "l": 2.2, "w": 1.1})
    assert bigger.name == "custom" and (bigger.width, bigger.length) == (1.1, 2.2)
    assert bigger != t7
    specs = dict(t7.specs)
    del specs["side_jaw_radius"]
    with pytest.raises(ValueError, match="side_jaw_radius"):
        build_pocket_table("broken", specs)
