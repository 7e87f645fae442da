"""The installed command: help, version, demo output, and bad input (exit 2, one line)."""

import re
import subprocess
import sys

import transverse as tv

CMD = [sys.executable, "-m", "transverse.cli"]


def run(*args):
    return subprocess.run([*CMD, *args], capture_output=True, text=True, timeout=300)


def test_help_and_version():
    out = run("--help")
    assert out.returncode == 0 and "demo" in out.stdout
    out = run("--version")
    assert out.returncode == 0 and tv.__version__ in out.stdout


def test_demo_prints_a_decaying_error_inside_the_tube():
    out = run("demo", "--duration", "4")
    assert out.returncode == 0, out.stderr
    rows = [line.split() for line in out.stdout.splitlines() if re.match(r"\s*\d+\.\d\s", line)]
    assert len(rows) == 5
    error = [float(r[2]) for r in rows]
    state = [float(r[1]) for r in rows]
    tube = float(re.search(r"<= ([0-9.]+)", out.stdout).group(1))
    # Prop. 3: x~ decays exponentially (K = -I), so |x| ends within the tube plus x~.
    assert error[-1] < 0.1 * error[0]
    assert state[-1] <= tube + error[-1] + 1e-9


def test_bad_input_is_one_line_and_exit_2():
    out = run("demo", "--eps", "-1")
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "--eps" in out.stderr
    assert "Traceback" not in out.stderr
