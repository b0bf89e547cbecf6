"""graflow experiment and graflow tradeoff: an output directory that cannot be made ends in
exit 5 (EXIT_IO) with one line naming the path and the reason, never a traceback."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from graflow.cli import EXIT_IO, app

SCENES = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
runner = CliRunner()


@pytest.fixture
def blocked(tmp_path):
    """A path below a regular file: no directory can be made there."""
    (tmp_path / "file").write_text("x")
    return tmp_path / "file" / "out"


@pytest.mark.parametrize("args", [
    ["experiment", "he-2022-dry", "--cells", "20", "--no-resolution-check", "-q"],
    ["tradeoff", str(SCENES / "dam_break_wet.yaml"), "--cells", "20", "-q"],
], ids=["experiment", "tradeoff"])
def test_an_unmakeable_output_directory_is_an_io_exit(args, blocked):
    res = runner.invoke(app, [*args, "-o", str(blocked)])
    assert res.exit_code == EXIT_IO, res.output
    err = res.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in res.output
    assert str(blocked) in err and "Not a directory" in err
