"""A newcomer's mistakes end in one line that says what to do, never a traceback."""

from __future__ import annotations

import pytest

from agents.evaluation.cli import main as evaluate_main
from agents.registry import unknown_agent
from agents.training.cli import main as train_main
from tether_gym.quickstart import main as quickstart_main


def _error(main, argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    return err[-1]


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--agent", "tension-limted"], "did you mean 'tension-limited'?"),
        (["--agent", "tension-limted"], "constant-<rate>mps"),  # the whole grammar
        (["--agent", "no/such/run"], "'no/such/run': no such file or folder"),
        (["--agent", "random", "--task", "Deplyo"], "did you mean 'deploy'?"),
        (["--agent", "random", "--env-kwarg", "initial_helium=9"], "initial_helium must be in"),
        (["--agent", "random", "--env-kwarg", "colour=red"], "not an option of task"),
    ],
)
def test_evaluate_mistakes_are_one_line(argv, expected, capsys):
    assert expected in _error(evaluate_main, argv, capsys)


def test_task_names_are_case_insensitive():
    from agents.evaluation.cli import _parser

    assert _parser().parse_args(["--agent", "random", "--task", "Deploy"]).task == ["deploy"]


def test_train_and_quickstart_mistakes_are_one_line(capsys):
    line = _error(
        train_main,
        ["--algo", "ppo", "--task", "deploy", "--env-kwarg", "wind_percentile=101"],
        capsys,
    )
    assert line.endswith("--env-kwarg: wind_percentile must be in [50, 99], got 101.0")
    line = _error(quickstart_main, ["--percentile", "120"], capsys)
    assert "the wind percentile must be in [50, 99], got 120" in line


def test_a_missing_run_folder_gets_its_nearest_sibling(tmp_path):
    (tmp_path / "ppo-deploy").mkdir()
    err = unknown_agent(str(tmp_path / "ppo-deplyo"), "deploy")
    assert "no such file or folder" in str(err) and str(tmp_path / "ppo-deploy") in str(err)
