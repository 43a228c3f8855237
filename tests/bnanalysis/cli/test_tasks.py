"""bnrobot tasks, --task on record/design/view, --coupling FILE and the per-role options."""

import json

import numpy as np
import pytest

from bnanalysis.cli import main
from logs.run import read_run
from sim.network import random_network
from sim.network_io import save_network, to_bnet


def test_tasks_lists_every_task(capsys):
    assert main(["tasks"]) == 0
    out = [line for line in capsys.readouterr().out.splitlines() if line and not line.startswith(" ")]
    assert out == [
        "clap-light  the paper's task: phototaxis until a clap, then antiphototaxis (sound + 4-bit light code)",
        "obstacles  obstacle avoidance: go straight, fast, away from walls and obstacles (8 IR proximity bits)",
        "phototaxis-obstacles  phototaxis around an obstacle: towards the light, sliding along a box (4 light + 2 front "
        "proximity bits)",
    ]
    assert main(["tasks", "-v"]) == 0
    out = capsys.readouterr().out
    assert "    role      right (output, 1 wide): default nodes x10" in out and "    score     s_t = (1 - pmax)" in out
    shortcuts = [line.split(None, 1)[1] for line in out.splitlines() if line.startswith("    shortcuts ")]
    assert shortcuts == ["read sets, early rejection, partial re-simulation (exact, in design runs)"] * 3


def test_record_any_task_and_bad_task(tmp_path, capsys):
    assert main(["record", "--task", "obstacles", "--trials", "2", "--steps", "50", "--nodes", "12", "--out", str(tmp_path / "o.mcap"), "-q"]) == 0
    run = read_run(tmp_path / "o.mcap")
    assert run.meta["task_name"] == "obstacles" and run.meta["roles"]["prox"] == [f"x{i}" for i in range(1, 9)]
    assert main(["record", "--task", "maze", "--out", str(tmp_path / "m.mcap")]) == 2
    assert ("The '--task' option must be one of ['clap-light', 'obstacles', 'phototaxis-obstacles'] or FILE.py:Class; got 'maze'."
            in capsys.readouterr().err)
    assert main(["view", str(tmp_path / "o.mcap"), "--task", "clap-light", "--out", str(tmp_path / "v.rrd")]) == 2
    assert "is of the task 'obstacles'" in capsys.readouterr().err


def test_record_roles_by_name_options_and_coupling_file(tmp_path, capsys):
    net = random_network(20, 3, rng=4)
    save_network(net, tmp_path / "plain.json")
    common = ["--trials", "2", "--steps", "60", "-q"]
    assert main(["record", "--network", str(tmp_path / "plain.json"), "--out", str(tmp_path / "a.mcap"), *common]) == 0
    # the same network with other names, in reversed line order: refused, then mapped by options or by a file
    names = [f"n{20 - i}" for i in range(20)]
    text = to_bnet(net.__class__(net.regulators, net.tables, names=names))
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    (tmp_path / "renamed.bnet").write_text("\n".join([lines[0], *reversed(lines[1:])]) + "\n")
    args = ["record", "--network", str(tmp_path / "renamed.bnet"), *common]
    assert main([*args, "--out", str(tmp_path / "b.mcap")]) == 2
    err = capsys.readouterr().err
    assert "lacks the default node names of the roles sound" in err and "--coupling FILE" in err and err.count("\n") == 1
    roles = ["--sound", "n20", "--light", "n19,n18,n17,n16", "--left", "n15", "--right", "n14"]
    assert main([*args, *roles, "--out", str(tmp_path / "b.mcap")]) == 0
    (tmp_path / "c.toml").write_text('sound = "n20"\nlight = ["n19", "n18", "n17", "n16"]\nleft = "n15"\nright = "n14"\n')
    assert main([*args, "--coupling", str(tmp_path / "c.toml"), "--out", str(tmp_path / "c.mcap")]) == 0
    a, b, c = (read_run(tmp_path / f"{x}.mcap") for x in "abc")
    for col in ("pos_x", "pos_y", "heading", "sector", "sound", "left", "right", "score"):
        assert np.array_equal(a.table[col], b.table[col]) and np.array_equal(a.table[col], c.table[col]), col
    assert b.meta["roles"]["light"] == ["n19", "n18", "n17", "n16"]


def test_design_task_iterations_is_the_whole_schedule(tmp_path, capsys):
    out = tmp_path / "d"
    assert main(["design", "--task", "obstacles", "--iterations", "40", "--phase-steps", "60", "--train", "3", "--test", "1",
                 "--out", str(out), "-q"]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["iterations"] == 40 and r["task"]["name"] == "obstacles" and r["task"]["params"]["trials"]["steps"] == 60
    assert r["train_error"] <= r["initial_train_error"]
    assert main(["design", "--task", "obstacles", "--iterations", "40", "50", "--out", str(tmp_path / "e")]) == 2
    assert "The '--iterations' option takes one value for a one-phase schedule (task 'obstacles'); got 2." in capsys.readouterr().err
    assert main(["design", "--iterations", "40", "--out", str(tmp_path / "e")]) == 2
    assert "takes two values (PHASE1 PHASE2) for the paper's two phases; got 1." in capsys.readouterr().err


def test_campaign_of_the_obstacle_task(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["campaign", "--task", "obstacles", "--iterations", "10", "--phase-steps", "80", "--train", "2", "--test", "2",
                 "--runs", "2", "--workers", "0", "--out", str(out)]) == 0
    shown = capsys.readouterr().out
    assert "task obstacles: successful (median training error and median test error < 0.5, assumed): " in shown
    assert json.loads((out / "runs" / "run_001" / "result.json").read_text())["task"]["name"] == "obstacles"
    assert (out / "runs.csv").is_file() and (out / "figure4_training.png").is_file()


@pytest.mark.slow  # the transition graph of 256 words has 65,280 edges (written as GraphML and JSON)
def test_analyze_an_obstacle_network_by_its_task(tmp_path):
    import pandas as pd

    from design.studies.baselines import avoider_network
    from sim.network_io import save_network

    f = tmp_path / "avoider.json"
    save_network(avoider_network(), f)
    out = tmp_path / "a"
    assert main(["analyze", str(f), "--task", "obstacles", "--out", str(out), "-q"]) == 0
    t = pd.read_csv(out / "attractors.csv", dtype=str)
    free = t[t["word"].isna()]  # the autonomous landscape (no input clamped): all 2^10 states in one basin
    assert free["basin_size"].tolist() == ["1024"]
    t = t[t["word"].notna()]
    assert len(t) == 256 and set(t["period"]) == {"1"}  # one fixed point under each of the 2^8 proximity words
    for _, row in t.iterrows():
        bits = [int(b) for b in row["word"][1:]]  # prox1..prox8 = ps0..ps7
        right_front, left_front = bits[0] or bits[1], bits[6] or bits[7]
        wheels = "b01" if right_front else ("b10" if left_front else "b11")
        assert row["outputs"] == wheels, row["word"]
        assert row["states"][1:9] == row["word"][1:]  # the clamped sensor nodes x1..x8 hold the word


def test_light_code_is_for_a_coupling_with_one(tmp_path, capsys):
    args = ["record", "--task", "phototaxis-obstacles", "--trials", "1", "--steps", "20", "--nodes", "10", "-q"]
    assert main([*args, "--light-code", "johnson", "--out", str(tmp_path / "j.mcap")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ("The '--light-code' option sets the light code of a task whose coupling has one (clap-light); "
                                     "the task 'phototaxis-obstacles' has none; got 'johnson'.") in err
    assert main([*args, "--light-code", "gray", "--out", str(tmp_path / "g.mcap")]) == 0  # the default: nothing to set
    assert main(["record", "--light-code", "johnson", "--trials", "1", "--steps", "20", "--out", str(tmp_path / "c.mcap"), "-q"]) == 0
    assert read_run(tmp_path / "c.mcap").meta["coupling"]["light_code"] == "johnson"
