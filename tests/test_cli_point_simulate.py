"""`vsatctl point --simulate --from-bits N`: the pointing target carried to a simulated move."""

import json

from vsatctl.cli.main import main

SITE = ["point", "--site", "42.0308,-93.6319,300"]


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_point_simulate_runs_the_elevation_move_to_the_target(capsys, tmp_path):
    png = tmp_path / "move.png"
    code, out, err = run(capsys, *SITE, "--sat", "-101", "--simulate", "--from-bits", "1000",
                         "--plot", str(png), "--json")
    assert code == 0, err
    d = json.loads(out)
    move = d["simulation"]
    assert move["target_bits"] == round(d["bits"])  # whole counts, as the firmware commands
    assert abs(move["final_bits"] - move["target_bits"]) <= 5
    assert move["overshoot_pct"] < 5
    assert png.read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run(capsys, *SITE, "--sat", "-101", "--simulate", "--from-bits", "1000")
    assert code == 0 and "elevation move" in out


def test_point_simulate_bad_input(capsys):
    for args, message in [
        (["--sat", "-101", "--simulate"], "needs --from-bits"),
        (["--sat", "-101", "--from-bits", "1000"], "go with --simulate"),
        (["--sat", "60", "--simulate", "--from-bits", "1000"], "not visible"),
        (["--sat", "-101", "--simulate", "--from-bits", "9999"], "start_bits must be within"),
        (["--all", "--simulate", "--from-bits", "1000"], "not --all"),
    ]:
        code, out, err = run(capsys, *SITE, *args)
        assert code == 2 and out == "" and message in err, (args, err)
        assert len(err.strip().splitlines()) == 1
