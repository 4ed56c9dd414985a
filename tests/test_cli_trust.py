"""A command line and files a user can trust (issue 13): help and version, exit codes, file
errors, divergence, messages that name the real cause, units, progress, figures, JSON size,
python-control."""

import argparse
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import rotortrim
from rotortrim import cli
from rotortrim.errors import EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FILE, EXIT_NOT_CONVERGED
from rotortrim.paper import UNSTABLE
from rotortrim.plotting import plot_trim

ENV = {**os.environ, "MPLBACKEND": "Agg"}


def run(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], capture_output=True,
                          text=True, timeout=timeout, env=ENV)


# ----------------------------------------------------------------------------- help, version
def _actions(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _actions(sub)
        else:
            yield parser.prog, action


def test_every_option_has_help_and_shows_its_default():
    parser = cli.build_parser()
    missing = []
    for prog, action in _actions(parser):
        if action.dest in ("help", "version", "command"):
            continue
        if not action.help:
            missing.append(f"{prog} {action.option_strings or action.dest}: no help")
    assert missing == []
    # the formatter shows defaults: e.g. trim's --tol and --max-periods
    text = run("trim", "--help").stdout
    assert "(default: 1e-06)" in text and "(default: 100)" in text and "exit status" in text


def test_top_level_help_says_what_the_tool_does_and_has_no_rst():
    p = run("--help")
    assert p.returncode == 0
    assert "trim and stabilize" in p.stdout.lower() and "``" not in p.stdout
    for code in (EXIT_NOT_CONVERGED, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FILE):
        assert f"  {code} " in p.stdout


def test_version():
    p = run("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"rotortrim {rotortrim.__version__}"


# ------------------------------------------------------------------------------ file errors
def test_missing_output_folders_are_created(tmp_path):
    out = tmp_path / "a" / "b" / "trim.json"
    p = run("trim", "flap", "--json", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    assert json.loads(out.read_text())["converged"]


def test_a_read_only_folder_is_one_line_and_exit_4(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):  # root ignores the mode bits: use a path under a file
            target = tmp_path / "file"
            target.write_text("")
            out = target / "trim.json"
        else:
            out = ro / "trim.json"
        p = run("trim", "flap", "--json", str(out), "--quiet")
    finally:
        ro.chmod(0o755)
    assert p.returncode == EXIT_FILE
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0] and "Traceback" not in p.stderr


def test_a_full_disk_is_one_line_and_exit_4():
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    p = run("trim", "flap", "--json", "/dev/full", "--quiet")
    assert p.returncode == EXIT_FILE
    assert "/dev/full" in p.stderr and "Traceback" not in p.stderr


def test_a_missing_sweep_file_for_plot_sweep_is_exit_4(tmp_path):
    p = run("plot-sweep", str(tmp_path / "nothing.csv"))
    assert p.returncode == EXIT_FILE and "nothing.csv" in p.stderr and "Traceback" not in p.stderr


def test_the_json_is_written_before_the_plot(tmp_path):
    """A plot that cannot be made (an unknown figure format) loses no result."""
    js, png = tmp_path / "t.json", tmp_path / "t.notaformat"
    p = run("trim", "flap", "--json", str(js), "--plot", str(png), "--quiet")
    assert p.returncode != 0 and "Traceback" not in p.stderr
    assert json.loads(js.read_text())["converged"]


def test_matrices_stay_out_of_the_json_unless_asked(tmp_path):
    js = tmp_path / "t.json"
    assert run("trim", "flap", "--json", str(js), "--quiet").returncode == 0
    assert "discrete_model" not in json.loads(js.read_text())
    assert run("trim", "flap", "--json", str(js), "--matrices", "--quiet").returncode == 0
    npz = np.load(tmp_path / "t.npz")
    assert {"A", "B", "G"} <= set(npz.files) and npz["A"].shape == (5, 5)


# ------------------------------------------------------------------------------- divergence
def test_a_diverging_trim_writes_its_history_and_exits_3(tmp_path):
    js = tmp_path / "case3.json"
    sets = [a for k, v in UNSTABLE.items() for a in ("--set", f"{k}={v}")]
    p = run("trim", "flap-lag-torsion", *sets, "--json", str(js), "--quiet")
    assert p.returncode == EXIT_DIVERGED, p.stderr
    assert "diverged in period" in p.stderr and "at t =" in p.stderr
    d = json.loads(js.read_text())
    assert d["diverged_in_period"] > 10 and len(d["trim_errors"]) == d["diverged_in_period"] - 1


def test_a_diverging_free_response_exits_3_with_its_history(tmp_path):
    js = tmp_path / "free.json"
    p = run("stabilize", "ground-resonance", "--no-control", "--periods", "1000", "--json",
            str(js), "--quiet")
    assert p.returncode == EXIT_DIVERGED
    d = json.loads(js.read_text())
    period = d["diverged_in_period"]
    assert f"period {period}" in p.stderr and len(d["periodicity"]) == period - 1


# -------------------------------------------------------------------- messages, bad requests
@pytest.mark.parametrize("steps", ["1", "2", "16"])
def test_a_step_beyond_rk4_stability_is_refused_with_the_number_needed(steps):
    p = run("trim", "flap-lag-torsion", "--steps", steps, "--quiet")
    assert p.returncode == EXIT_BAD_INPUT
    assert "too coarse" in p.stderr and "use at least" in p.stderr and "Riccati" not in p.stderr


def test_a_coarse_step_is_refused_in_python_too():
    m = rotortrim.models.flap_lag_torsion()
    with pytest.raises(rotortrim.InputError, match="use at least 36 steps"):
        rotortrim.trim(m, steps_per_period=2)
    with pytest.raises(rotortrim.InputError, match="too coarse"):
        rotortrim.floquet(m, steps_per_period=8)


def test_a_huge_step_count_is_one_line():
    p = run("trim", "flap", "--steps", "99999999999999999999")
    assert p.returncode == EXIT_BAD_INPUT and "too large" in p.stderr
    assert "Traceback" not in p.stderr and "OverflowError" not in p.stderr


def _first_stderr_line(*args) -> str:
    """The first line a long CLI run writes to stderr; the run is then killed."""
    p = subprocess.Popen([sys.executable, "-m", "rotortrim.cli", *args], stderr=subprocess.PIPE,
                         text=True, env=ENV)
    try:
        return p.stderr.readline()
    finally:
        p.kill()
        p.wait()
        p.stderr.close()


def test_a_long_run_says_how_long_before_it_starts():
    line = _first_stderr_line("trim", "flap-lag-torsion", "--steps", "5000000",
                              "--max-periods", "1000", "--quiet")
    assert "this run may take about" in line and "Ctrl-C" in line


def test_newton_on_an_unreachable_target_names_the_cause():
    """θ_c and θ_s cannot set the coning of a hovering blade independently of θ0 when the
    controls are degenerate: a model whose constraint does not depend on its control."""
    def rhs(t, x, th):
        return [x[1], -x[0] - 0.1 * x[1]]

    def g(t, x, th):
        return [x[0] + 0.0 * th[0]]

    m = rotortrim.Model.from_python(rhs, constraints=g, n_states=2, n_controls=1,
                                    period=2 * np.pi, targets=[0.1])
    with pytest.raises(rotortrim.TrimNotConverged, match="singular"):
        rotortrim.trim(m, method="newton")


def test_a_floquet_analysis_without_an_isolated_orbit_names_the_cause():
    def rhs(t, x, th):  # a steady drift with a neutral state: Φ = I, x(τ) − x0 = (τ, 0)
        return [1.0 + 0.0 * x[0], 0.0 * x[1]]

    m = rotortrim.Model.from_python(rhs, n_states=2, n_controls=1, period=2 * np.pi)
    with pytest.raises(rotortrim.TrimNotConverged, match="no isolated periodic orbit"):
        rotortrim.floquet(m)


@pytest.mark.parametrize("bad, match", [
    (lambda t, x, th: [1j * x[0], x[1]], "complex"),
    (lambda t, x, th: ["1.0", "2.0"], "strings"),
])
def test_a_user_rhs_returning_complex_or_strings_is_refused_at_the_first_call(bad, match):
    m = rotortrim.Model.from_python(bad, n_states=2, n_controls=1, period=1.0)
    with pytest.raises(rotortrim.InputError, match=match):
        rotortrim.period_map(m, [0.1, 0.0], [0.0])


# ------------------------------------------------------------------------- units, progress
def test_controls_print_in_their_own_unit():
    ring = run("trim", "ring", "--set", "n=10", "--quiet")
    assert ring.returncode == 0
    controls = [ln for ln in ring.stdout.splitlines() if ln.strip().startswith("u")]
    assert controls and not any("rad" in ln for ln in controls)
    flap = run("trim", "flap", "--quiet").stdout
    assert "theta0" in flap and "deg)" in flap
    gr = run("stabilize", "ground-resonance", "--measure", "pitch,roll", "--quiet").stdout
    assert "N·m" in gr


def test_the_progress_bar_completes_on_convergence(monkeypatch):
    prog = cli._Progress(quiet=True, what="trim")
    prog.enabled = True
    with prog:
        res = rotortrim.trim(rotortrim.models.flap(), progress=prog, max_periods=100)
        prog.finish(res.converged)
        task = prog._p.tasks[0]
        assert res.iterations < 100 and task.completed == task.total == 100
        assert "error" in task.fields["level"]


# --------------------------------------------------------------------------------- figures
def test_overlaid_runs_stay_visible_when_they_coincide():
    m = rotortrim.models.flap_lag_torsion()
    a = rotortrim.trim(m, floquet=False)
    b = rotortrim.trim(m, measure="trim-errors", floquet=False)
    fig = plot_trim(b, overlay=a, labels=("observer", "all states"))
    lines = fig.axes[0].get_lines()
    main = [ln for ln in lines if ln.get_label().endswith("observer")]
    over = [ln for ln in lines if ln.get_label().endswith("all states")]
    assert main and over
    for x, y in zip(main, over):
        assert (x.get_linestyle(), x.get_marker()) != (y.get_linestyle(), y.get_marker())
        assert y.get_linewidth() > x.get_linewidth()  # the overlay is drawn wider, beneath


def test_a_diverging_run_does_not_set_the_scale():
    m = rotortrim.models.flap_lag_torsion(**UNSTABLE)
    with pytest.raises(rotortrim.SimulationDiverged) as info:
        rotortrim.trim(m, max_periods=200)
    diverged = info.value.result
    good = rotortrim.trim(m, strategy="scheduled", floquet=False)
    fig = plot_trim(good, overlay=diverged)
    lo, hi = fig.axes[1].get_ylim()  # the controls' panel, in degrees
    span = np.degrees(np.ptp(good.control_history))
    assert hi - lo < 3 * span
    assert np.degrees(np.abs(diverged.control_history)).max() > hi


def test_log_panels_show_at_least_two_decades_labelled():
    res = rotortrim.stabilize(rotortrim.models.ground_resonance(), control=False, periods=20)
    fig = res.plot()
    lo, hi = fig.axes[-1].get_ylim()
    assert np.log10(hi) - np.log10(lo) >= 1.0 - 1e-12
    assert "rad" in fig.axes[-1].get_ylabel() and "rad/s" in fig.axes[-1].get_ylabel()


# ----------------------------------------------------------------------------- ecosystem
def test_discrete_system_is_a_python_control_state_space_that_round_trips():
    control = pytest.importorskip("control")
    res = rotortrim.trim(rotortrim.models.flap(), floquet=False)
    sys_ = res.discrete_system()
    assert isinstance(sys_, control.StateSpace) and sys_.dt == pytest.approx(2 * np.pi)
    np.testing.assert_array_equal(sys_.A, res.A)
    K, S, E = control.dlqr(sys_, np.eye(5), np.eye(3))
    np.testing.assert_allclose(K, rotortrim.dlqr(res.A, res.B).G, rtol=1e-8, atol=1e-10)


def test_an_undetectable_observer_is_worded_for_the_observer():
    """Measuring β alone cannot see the trim errors' integrators; C = 0 sees nothing."""
    p = run("trim", "flap", "--measure", "beta", "--quiet")
    assert p.returncode == EXIT_BAD_INPUT
    assert "observer cannot be designed" in p.stderr and "beta0" in p.stderr
    assert "(A, B) is not stabilizable" not in p.stderr

    def rhs(t, x, u):  # an unstable oscillator
        return [x[1], -0.5 * x[0] + 0.02 * x[1] + u[0]]

    m = rotortrim.Model.from_python(rhs, n_states=2, n_controls=1, period=2 * np.pi)
    with pytest.raises(rotortrim.RiccatiError, match="do not see the mode") as info:
        rotortrim.stabilize(m, measure=np.zeros((1, 2)), periods=2)
    assert "|λ| = 1.06" in str(info.value)


def test_dlqr_and_dare_take_state_space_objects():
    control = pytest.importorskip("control")
    signal = pytest.importorskip("scipy.signal")
    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(5, 5)), rng.normal(size=(5, 2))
    Q, R = np.eye(5), 2 * np.eye(2)
    ref = rotortrim.dlqr(A, B, Q, R)
    for sys_ in (control.ss(A, B, np.eye(5), 0, 1.0), signal.StateSpace(A, B, np.eye(5),
                                                                        np.zeros((5, 2)), dt=1.0)):
        got = rotortrim.dlqr(sys_, Q, R)
        np.testing.assert_allclose(got.G, ref.G, rtol=1e-12)
        np.testing.assert_allclose(rotortrim.dare(sys_, Q, R), ref.P, rtol=1e-12)
    K, S, E = control.dlqr(control.ss(A, B, np.eye(5), 0, 1.0), Q, R)
    np.testing.assert_allclose(ref.G, K, rtol=1e-8)
    np.testing.assert_allclose(ref.P, S, rtol=1e-8)


def test_a_huge_grid_is_refused_and_a_large_one_announced(tmp_path):
    p = run("sweep", "flap", "--grid", "mu=0:0.5:10000", "--grid", "gamma=1:10:10000",
            "--out", str(tmp_path / "huge.csv"))
    assert p.returncode == EXIT_BAD_INPUT and "100,000,000 cases" in p.stderr
    line = _first_stderr_line("sweep", "flap", "--grid", "mu=0:0.5:200", "--grid",
                              "gamma=1:10:100", "--out", str(tmp_path / "large.csv"), "--quiet")
    assert "20,000 cases" in line and "--resume" in line
