"""The consoles of report/: what reaches stderr when it is a file or a pipe."""

from ssto_cli.report.console import count_progress


def test_progress_lines_into_a_pipe_are_not_wrapped(capsys):
    line = "ok        case 3/12 0123456789abcdef (" + ", ".join(
        f"constraints.heating.limit={k}00 BTU/ft**2/s" for k in range(3, 6)) + "; 12.5 s, cold)"
    assert len(line) > 120
    with count_progress("sweep long-lines", 2) as bar:
        bar.advance(line)
        bar.note("case 2: " + line)
    err = capsys.readouterr().err
    assert line + "\n" in err
    assert "case 2: " + line + "\n" in err
