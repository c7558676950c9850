"""The curated public API and the command line's start-up."""

import subprocess
import sys

import vsatctl


def test_every_public_name_resolves():
    for name in vsatctl.__all__:
        assert getattr(vsatctl, name) is not None, name
    assert sorted(vsatctl.__all__) == sorted(vsatctl._SOURCES)


def test_an_unknown_name_is_an_attribute_error():
    try:
        vsatctl.no_such_thing  # noqa: B018
    except AttributeError as err:
        assert "no_such_thing" in str(err)
    else:
        raise AssertionError("expected AttributeError")


def test_import_and_a_light_command_do_not_load_the_heavy_libraries():
    # The CLI imports a command's module only when it runs (cli.main.LazyGroup), and
    # `import vsatctl` imports nothing heavy: python-control, scipy.stats and matplotlib stay
    # out.  numba is loaded (about 0.1 s, no compilation) because loading a profile validates
    # its [loop] through the control blocks' specs, whose module holds the compiled laws.
    code = ("import sys, vsatctl; from vsatctl.cli.main import main; "
            "main(['kinematics', '--elevation', '30', '--json']); "
            "print(sorted(m for m in ('control', 'scipy.stats', 'matplotlib') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"


def test_version_option():
    from vsatctl.cli.main import main

    assert main(["--version"]) == 0
