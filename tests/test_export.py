"""--mat on simulate, montecarlo and identify (scipy.io.loadmat reads back what the run printed)."""

import json

import numpy as np
import pytest
from scipy.io import loadmat

from vsatctl.cli.main import main
from vsatctl.export import write_mat
from vsatctl.ident import synthetic, write_log


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_simulate_mat_holds_every_series_and_the_metrics(capsys, tmp_path):
    mat = tmp_path / "run.mat"
    csv = tmp_path / "run.csv"
    args = ("simulate", "--to", "1100", "--duration", "3", "--json")
    code, out, err = run(capsys, *args, "--mat", str(mat), "--csv", str(csv))
    assert code == 0, err
    m = loadmat(mat, squeeze_me=True)
    table = np.genfromtxt(csv, delimiter=",", names=True)
    for name in table.dtype.names:  # the same series as the CSV (which rounds to 6 digits)
        np.testing.assert_allclose(m[name], table[name], rtol=1e-5, atol=1e-9)
    summary = json.loads(out)
    assert float(m["metrics"]["overshoot_pct"]) == pytest.approx(summary["overshoot_pct"])
    assert m["scenario"]["target_bits"] == 1100


def test_montecarlo_mat_holds_the_per_scenario_values(capsys, tmp_path):
    mat = tmp_path / "mc.mat"
    code, out, err = run(
        capsys, "montecarlo", "--n", "16", "--seed", "3", "--json", "--mat", str(mat)
    )
    assert code == 0, err
    m = loadmat(mat, squeeze_me=True)
    d = json.loads(out)
    assert m["values"]["overshoot_pct"].item().shape == (16,)
    assert int(m["n"]) == d["n"] == 16
    p50 = float(m["summary"]["overshoot_pct"].item()["p50"])
    assert p50 == pytest.approx(d["summary"]["overshoot_pct"]["p50"])


def test_identify_openloop_mat(capsys, tmp_path):
    f = write_log(tmp_path / "ol.csv", synthetic.openloop_step_log(noise_bits=0.5, seed=2))
    mat = tmp_path / "ol.mat"
    code, out, err = run(capsys, "identify", "openloop", str(f), "--json", "--mat", str(mat))
    assert code == 0, err
    m = loadmat(mat, squeeze_me=True)
    assert float(m["c"]) == pytest.approx(json.loads(out)["c"])


@pytest.mark.parametrize("cmd", [["simulate"], ["montecarlo", "--n", "4"]])
def test_mat_needs_the_mat_suffix(capsys, tmp_path, cmd):
    code, out, err = run(capsys, *cmd, "--mat", str(tmp_path / "x.csv"))
    assert code == 2 and "must end in .mat" in err and len(err.strip().splitlines()) == 1


def test_write_mat_names_and_none():
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        p = write_mat(Path(d) / "x.mat", {"a-b": [1, 2], "1x": None, "s": {"k": "v"}})
        m = loadmat(p, squeeze_me=True)
        assert list(m["a_b"]) == [1.0, 2.0] and m["v_1x"].size == 0 and m["s"]["k"] == "v"
