"""The warm-up command: what it compiles, its progress lines, and a mistake in one line."""

from __future__ import annotations

import io

import pytest

from tether_gym import warmup


def test_warm_up_runs_each_environment_single_and_batched_with_a_line_per_step():
    log = io.StringIO()
    times = warmup.warm_up(["deploy-v2"], stream=log)  # case and prefix are optional
    assert list(times) == [
        "tether_gym/Deploy-v2 (one environment)",
        "tether_gym/Deploy-v2 (batched, parallel)",
    ]
    lines = log.getvalue().splitlines()
    assert lines[0] == "warm-up 1/2: tether_gym/Deploy-v2 (one environment) ..."
    assert lines[1].startswith("warm-up 1/2: done in ") and lines[3].startswith("warm-up 2/2")


def test_the_full_warm_up_covers_every_registered_environment_and_the_simulator():
    labels = [label for label, _ in warmup.targets()]
    for env_id in ("Deploy-v2", "Retrieve-v2", "Station-v2"):
        assert f"tether_gym/{env_id} (one environment)" in labels
        assert f"tether_gym/{env_id} (batched, parallel)" in labels
    assert labels[-1].startswith("the physics simulator")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_ends_with_a_newline():
    term = _Terminal()
    bar = warmup._Bar(2, term)
    for label in ("a", "b"):
        bar.start(label)
        bar.finish()
    out = term.getvalue()
    assert "\r\033[K[##########..........] 1/2 a (0 s)" in out
    assert out.endswith("[####################] 2/2 b (0 s)\n") and out.count("\n") == 1


def test_an_unknown_environment_is_one_line_naming_the_choices(capsys):
    with pytest.raises(SystemExit) as exc:
        warmup.main(["Deplyo-v2"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "unknown environment 'Deplyo-v2'" in err and "tether_gym/Deploy-v2" in err
