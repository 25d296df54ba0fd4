"""The CLI on a terminal: `cotopp sweep` shows its progress bar on stderr when that is a
terminal (here a pseudo-terminal), and writes none into a pipe or file."""

import os
import pty
import select
import subprocess

from conftest import CLI, ROOT, run

SCRIPT = ROOT / "scripts" / "paper1989.rhai"
# 40 points: long enough for a frame or two of the bar, short enough for the suite.
AXES = ["--set", "mass=0.5:1.475:0.025"]


def _stderr_on_a_terminal(args):
    """Runs the CLI with stderr on a pseudo-terminal; returns (status, what it showed)."""
    master, slave = pty.openpty()
    p = subprocess.Popen([str(CLI), *args], stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    shown = b""
    while True:
        ready, _, _ = select.select([master], [], [], 60)
        if not ready:
            p.kill()
            raise AssertionError("the sweep showed nothing for 60 s")
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the terminal's other end closed: the process is gone
            break
        if not chunk:
            break
        shown += chunk
    os.close(master)
    return p.wait(timeout=60), shown.decode(errors="replace")


def test_a_sweep_shows_its_progress_on_a_terminal(tmp_path):
    out = tmp_path / "sweep.csv"
    status, shown = _stderr_on_a_terminal(["sweep", SCRIPT, *AXES, "--csv", out])
    assert status == 0, shown
    assert "/40 plans" in shown, shown
    assert f"wrote {out}" in shown
    assert len(out.read_text().splitlines()) == 41


def test_a_sweep_into_a_pipe_shows_no_bar(tmp_path):
    p = run("sweep", SCRIPT, *AXES, "--csv", tmp_path / "sweep.csv")
    assert "plans," not in p.stderr and "/40" not in p.stderr, p.stderr
    assert "40 of 40 points planned" in p.stderr
