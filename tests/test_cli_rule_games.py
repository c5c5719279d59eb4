"""``--game`` on evaluate and match: the rule games from the command line."""

from __future__ import annotations

import json

import pytest

from cuelearn.cli.main import main
from cuelearn.experiments.evaluate import METRICS


def _err(capsys) -> str:
    return capsys.readouterr().err.strip()


def test_match_planner_beats_random_in_nine_ball(capsys):
    """The issue's check: the planner wins at least 15 of 16 frames against
    random (random fouls on ~80% of its shots, so the planner has ball in hand
    almost always; a fair coin would win 15 or more of 16 with p = 0.0003)."""
    assert main(["match", "planner:rank=1", "random", "--game", "nine-ball", "--frames", "16", "--seed", "11",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["game"] == "nine-ball" and out["frames"] == 16
    assert out["won_a"] >= 15, out
    assert out["fouls_per_frame_b"] > out["fouls_per_frame_a"]


def test_evaluate_in_eight_ball_keeps_the_metric_keys_and_adds_fouls(capsys):
    assert main(["evaluate", "planner:rank=1", "random", "--game", "eight-ball", "--games", "2", "--seed", "4",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["game"] == "eight-ball" and out["layouts"] == "rack"
    planner, rnd = out["players"]
    for row in (planner, rnd):
        assert set(METRICS) | {"foul_rate"} <= set(row)
    # 2 racks: the planner pots a legal ball on most shots, random on few, and fouls far more
    assert planner["pot_rate"]["mean"] > 0.5 > rnd["pot_rate"]["mean"]
    assert rnd["foul_rate"]["mean"] > 0.5 > planner["foul_rate"]["mean"]


@pytest.mark.parametrize("argv, message", [
    (["evaluate", "random", "--game", "nine-ball", "--layouts", "random"], "evaluated from the rack"),
    (["evaluate", "taught", "--game", "nine-ball"], "plays paper, not nine-ball"),
    (["match", "random", "taught", "--game", "eight-ball", "--frames", "1"], "plays paper, not eight-ball"),
    (["match", "random", "random", "--game", "eight-ball", "--ray", "127.0.0.1:1"], "--ray plays the paper's game"),
    (["ladder", "random", "expert:rank=1", "--game", "nine-ball", "--out", "/nonexistent/x"],
     "plays paper, not nine-ball"),
    (["ladder", "random", "planner:rank=1", "--game", "nine-ball", "--ray", "127.0.0.1:1", "--out", "/nonexistent/x"],
     "--ray plays the paper's game"),
])
def test_bad_game_requests_are_one_sentence(argv, message, capsys):
    assert main(argv) == 2
    err = _err(capsys)
    assert message in err and "Traceback" not in err and len(err.splitlines()) == 1, err


# ---------------------------------------------------------------- ladder --game


def test_ladder_of_nine_ball_plays_frames_fits_elo_and_resumes(tmp_path, capsys):
    """Frames of nine-ball between the players, Elo from the frames won; the
    results log and its CRC as the paper's ladder keeps them, and a run cut
    after its first frame, run again, ends with the uninterrupted run's table."""
    out = tmp_path / "ladder"
    argv = ["ladder", "random", "planner:rank=1", "--game", "nine-ball", "--frames-per-pair", "2", "--seed", "3",
            "--max-shots", "60", "--out", str(out), "--json", "--no-progress"]
    assert main(argv) == 0
    full = json.loads(capsys.readouterr().out)
    assert full["args"]["game"] == "nine-ball"
    pair = full["pairs"][0]
    assert pair["frames"] == 2 and pair["wins"] + pair["draws"] + pair["losses"] == 2
    assert pair["pots_per_frame_b"] > pair["pots_per_frame_a"]  # the planner pots, random hardly
    top = full["players"][0]
    assert top["spec"] == "planner:rank=1" and top["elo"] > 0
    lines = (out / "results.jsonl").read_bytes().splitlines(keepends=True)
    assert len(lines) == 2
    recs = [json.loads(x) for x in lines]
    assert all(r["winner"] in ("A", "B", None) and r["ended"] in ("won", "shot limit") for r in recs)
    # cut the log back to its first frame (a kill): the CRC file records it, the run plays frame 1 again
    import zlib

    (out / "results.jsonl").write_bytes(lines[0])
    (out / "results.crc").write_text(json.dumps({"offset": len(lines[0]), "crc": zlib.crc32(lines[0])}))
    (out / "ladder.json").unlink()
    assert main(argv) == 0
    again = json.loads(capsys.readouterr().out)
    assert again == full
    assert (out / "results.jsonl").read_bytes().splitlines(keepends=True) == lines


def test_ladder_refuses_a_changed_game_and_a_hand_edited_rule_record(tmp_path, capsys):
    out = tmp_path / "ladder"
    base = ["ladder", "random", "planner:rank=1", "--frames-per-pair", "1", "--max-shots", "30", "--out", str(out),
            "--json", "--no-progress"]
    assert main(base + ["--game", "eight-ball"]) == 0
    capsys.readouterr()
    assert main(base) == 2  # the paper's ladder in a folder of eight-ball
    assert "other arguments (game" in _err(capsys)
    # a record whose score does not follow its winner reads as damaged, whatever the CRC says
    import zlib

    rec = json.loads((out / "results.jsonl").read_text())
    rec["score_a"] = 1.0 - rec["score_a"] if rec["winner"] else 1.0
    data = (json.dumps(rec, sort_keys=True) + "\n").encode()
    (out / "results.jsonl").write_bytes(data)
    (out / "results.crc").write_text(json.dumps({"offset": len(data), "crc": zlib.crc32(data)}))
    assert main(base + ["--game", "eight-ball"]) == 2
    assert "inconsistent record" in _err(capsys)


def test_paper_ladder_arguments_are_unchanged_by_the_game_option(tmp_path, capsys):
    out = tmp_path / "ladder"
    assert main(["ladder", "random", "expert:rank=1", "--frames-per-pair", "2", "--tables", "2", "--out", str(out),
                 "--json", "--no-progress"]) == 0
    capsys.readouterr()
    args = json.loads((out / "ladder-args.json").read_text())
    assert "game" not in args and set(args) == {"format", "players", "frames_per_pair", "seed", "table",
                                                "max_shots", "max_speed"}
    assert "points" in (out / "results.jsonl").read_text()
