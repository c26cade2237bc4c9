"""A bad trial does not sink the batch: a trial whose state turns non-finite is stopped
with status 1 (engine), trials.parquet says why in its status/error columns, and every
other trial is bit-identical to a clean run. Plus: corrupt or foreign files given to
analysis.load / plots / replay are a clear error, and no user input reaches eval/pickle."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import compose
from test_determinism import assert_identical, trial_arrays

import swarmvec
from swarmvec import analysis, api, batch, io, tables
from swarmvec.engine import STATUS_NONFINITE, STATUS_OK

ROOT = Path(__file__).resolve().parent.parent
POINTS = [
    ("sim.max_steps=2500", "prey.x_m=9.0", "prey.y_m=4.0"),
    ("sim.max_steps=2500", "strategy=random_walk", "n_robots=7"),
]
IDS = np.array([(g, k) for g in range(2) for k in range(6)], dtype=np.int64)


def poison(b, t, field, robot=None, value=np.nan):
    a = getattr(b.state, field)
    if robot is None:
        a[t] = value
    else:
        a[t, robot] = value


def fresh(cfgs):
    return batch.make_batch(cfgs, 0, 21, record_robots=True, trial_ids=IDS)


@pytest.fixture(scope="module")
def cfgs():
    return [compose(*p) for p in POINTS]


@pytest.fixture(scope="module")
def clean(cfgs):
    return batch.run(fresh(cfgs), chunk_steps=800)


# Found at dfa1336: engine.py's non-finite check looked at positions and headings only,
# after the arena clamp min(max(x, r), W - r) had turned an infinite position back into a
# finite one, so a prey with an infinite velocity stayed pinned to a wall and the trial ran
# to max_steps with status 0 (prey_speed = inf in the records, path_m ~ 2e4 m). The engine
# in progress stops it; tables.py flags it either way (the test below).
@pytest.mark.parametrize(
    "field,robot,value",
    [
        ("x", 0, np.nan),
        ("phi", 2, np.inf),
        ("speed", 1, np.nan),
        ("prey_x", None, np.nan),
        ("yaw_rate", 4, np.nan),
        ("prey_vx", None, np.nan),
        ("prey_vy", None, -np.inf),
        ("prey_vx", None, np.inf),
    ],
)
def test_a_nan_trial_is_stopped_and_the_others_are_unaffected(cfgs, clean, field, robot, value):
    bad = [3, 8]
    b = fresh(cfgs)
    for t in bad:
        poison(b, t, field, robot, value)
    batch.run(b, chunk_steps=800)
    assert b.state.done.all()
    for t in range(len(IDS)):
        if t in bad:
            if not (field in ("prey_vx", "prey_vy") and np.isinf(value)):
                assert b.state.status[t] == STATUS_NONFINITE, (field, t)
                assert b.state.step[t] < clean.state.step[t]
        else:
            assert b.state.status[t] == STATUS_OK
            assert_identical(trial_arrays(b, t), trial_arrays(clean, t), f"trial {t} beside NaN")
    grids = [{"prey_mass": c["prey_mass"], "recruit": c["recruit"], "n_robots": c["n_robots"]} for c in cfgs]
    fr = tables.frames(b, grids)
    tr = fr["trials"]
    assert tr.loc[bad, "status"].tolist() == ["nonfinite"] * 2
    for t in bad:
        err = tr.loc[t, "error"]
        assert "non-finite" in err and "\n" not in err
        if b.state.status[t] == STATUS_NONFINITE:
            assert f"at step {int(b.state.step[t])}" in err
    ok = tr.drop(index=bad)
    assert (ok["status"] == "ok").all() and (ok["error"] == "").all()
    # the tables of the good trials are those of the clean batch
    cl = tables.frames(clean, grids)
    pd.testing.assert_frame_equal(ok, cl["trials"].drop(index=bad), check_exact=True)
    keep = ~fr["trajectories"].set_index(["point", "trial"]).index.isin([tuple(IDS[t]) for t in bad])
    keep_c = ~cl["trajectories"].set_index(["point", "trial"]).index.isin([tuple(IDS[t]) for t in bad])
    pd.testing.assert_frame_equal(
        fr["trajectories"][keep].reset_index(drop=True),
        cl["trajectories"][keep_c].reset_index(drop=True),
        check_exact=True,
    )
    # no NaN leaks into the recorded samples of a stopped trial's table rows
    assert not fr["trajectories"][["prey_x", "prey_y"]].isna().any().any()


@pytest.mark.parametrize("field", ["prey_vx", "prey_vy"])
def test_tables_flag_a_trial_the_engine_let_run_on_with_an_infinite_velocity(cfgs, clean, field):
    """Whether or not the engine stops it, trials.parquet must not call it ok."""
    b = fresh(cfgs)
    poison(b, 3, field, None, np.inf)
    batch.run(b, chunk_steps=800)
    grids = [{"prey_mass": c["prey_mass"], "recruit": c["recruit"], "n_robots": c["n_robots"]} for c in cfgs]
    tr = tables.frames(b, grids)["trials"]
    assert tr.loc[3, "status"] == "nonfinite" and "non-finite" in tr.loc[3, "error"]
    assert (tr.drop(index=3)["status"] == "ok").all()
    for t in range(len(IDS)):
        if t != 3:
            assert_identical(trial_arrays(b, t), trial_arrays(clean, t), f"trial {t}")


def test_a_nan_trial_in_a_written_sweep(tmp_path, monkeypatch):
    """Through the API and the chunked writer: trials.parquet names the bad trial's
    status and error; every other row equals the clean sweep's."""
    ov = ["prey_mass=3,4.5", "sim.max_steps=2500", "prey.x_m=9.0", "prey.y_m=4.0"]
    clean_t, clean_tj = swarmvec.run(ov, trials=4, seed=2, out=tmp_path / "clean")
    real = batch.make_batch

    def injecting(*a, **kw):
        b = real(*a, **kw)
        b.state.x[5, 1] = np.nan  # point 1, trial 1
        return b

    monkeypatch.setattr(api.B, "make_batch", injecting)
    out = tmp_path / "bad"
    swarmvec.run(ov, trials=4, seed=2, out=out)
    t = pd.read_parquet(out / "trials.parquet")
    row = t[(t["point"] == 1) & (t["trial"] == 1)].iloc[0]
    assert row["status"] == "nonfinite" and row["error"].startswith("non-finite state")
    others = (t["point"] != 1) | (t["trial"] != 1)
    pd.testing.assert_frame_equal(
        t[others].reset_index(drop=True), clean_t[others].reset_index(drop=True), check_exact=True
    )
    assert (clean_t["error"] == "").all() and str(t["error"].dtype) in ("object", "str", "string")
    tj = pd.read_parquet(out / "trajectories.parquet")
    k = (tj["point"] != 1) | (tj["trial"] != 1)
    kc = (clean_tj["point"] != 1) | (clean_tj["trial"] != 1)
    pd.testing.assert_frame_equal(
        tj[k].reset_index(drop=True), clean_tj[kc].reset_index(drop=True), check_exact=True
    )


# ------------------------------------------------------------------ corrupt and foreign files


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    out = tmp_path_factory.mktemp("good") / "run"
    swarmvec.run(["sim.max_steps=300"], trials=2, seed=1, out=out, record="robots")
    return out


def _copy(good, dest):
    import shutil

    shutil.copytree(good, dest)
    return dest


CORRUPTIONS = {
    "garbage bytes": lambda p: p.write_bytes(b"\x00\x01 this is not parquet" * 50),
    "empty file": lambda p: p.write_bytes(b""),
    "truncated": lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
    "tail cut": lambda p: p.write_bytes(p.read_bytes()[:-12]),
    "foreign parquet": lambda p: pd.DataFrame({"a": [1, 2]}).to_parquet(p),
    "foreign with our columns": lambda p: pd.read_parquet(p).to_parquet(p),
    "a directory": lambda p: (p.unlink(), p.mkdir()),
    "text": lambda p: p.write_text("point,trial\n0,0\n"),
    "flipped bytes": lambda p: p.write_bytes(
        bytes(b ^ 0xFF if 200 < i < 400 else b for i, b in enumerate(p.read_bytes()))
    ),
}


@pytest.mark.parametrize("table", ["trials", "trajectories", "robots"])
@pytest.mark.parametrize("how", list(CORRUPTIONS))
def test_corrupt_or_foreign_tables_give_a_clear_error(good, tmp_path, table, how, capsys):
    from swarmvec import plots, replay

    out = _copy(good, tmp_path / "run")
    CORRUPTIONS[how](out / f"{table}.parquet")
    name = re.escape(str(out / f"{table}.parquet"))
    if table != "robots":
        with pytest.raises(io.ResultsError, match=name):
            analysis.load(out)
    else:
        with pytest.raises(io.ResultsError, match=name):
            analysis.load_robots(out)
    for main, args in ((replay.main, [str(out), "--trial", "0"]),) + (
        ((plots.main, [str(out)]),) if table != "robots" else ()
    ):
        rc = main(args)
        err = capsys.readouterr().err
        assert rc == 2, (how, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("how", ["garbage", "list", "missing", "no points", "bad points"])
def test_a_corrupt_manifest_gives_a_clear_error(good, tmp_path, how, capsys):
    from swarmvec import plots

    out = _copy(good, tmp_path / "run")
    m = out / "manifest.json"
    if how == "garbage":
        m.write_text("{{{")
    elif how == "list":
        m.write_text("[1, 2]")
    elif how == "no points":
        m.write_text('{"format": "swarmvec-results/1"}')
    elif how == "bad points":
        m.write_text('{"format": "swarmvec-results/1", "points": [1, {"config": 2}]}')
    else:
        m.unlink()
    rc = plots.main([str(out), "--dest", str(tmp_path / "figs")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err


def test_no_eval_exec_or_pickle_of_user_input():
    src = "\n".join(p.read_text() for p in (ROOT / "swarmvec").rglob("*.py"))
    # the one pickle: config's grid composer copies the base config it composed a moment
    # before by loading that object's own pickle (bytes it made in memory, nothing read)
    own = ["import pickle\n", "pickle.dumps(\n", "pickle.HIGHEST_PROTOCOL", "pickle.loads(base)"]
    config = (ROOT / "swarmvec" / "config.py").read_text()
    assert [config.count(t) for t in own] == [1, 1, 1, 1]
    assert "= pickle.dumps(\n                        compose(" in config
    for t in own:
        src = src.replace(t, "")
    for pat in (
        r"\beval\(",
        r"\bexec\(",
        r"\bpickle\b",
        r"allow_pickle\s*=\s*True",
        r"yaml\.load\(",
        r"yaml\.unsafe_load",
        r"__import__\(",
        r"\bmarshal\b",
        r"shell\s*=\s*True",
    ):
        assert not re.search(pat, src), pat
