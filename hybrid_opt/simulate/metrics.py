"""Performance metrics of one run against the ideal response (2.2) / (5.4) / (6.12)."""

from __future__ import annotations

import numpy as np

SETTLING_BAND = 0.02


#: a commanded step below this fraction of the position scale counts as none
NO_STEP = 1e-12
#: notes of the metrics that are null (JSON ``metric_notes``)
NO_STEP_NOTE = "no commanded step (x0 = x_init): overshoot and settling are undefined"
NOT_MOVED_NOTE = ("the run ends where it started (final - x_init below 1e-6 of the "
                  "commanded step): overshoot and settling are undefined")
NOT_SETTLED_NOTE = "not settled within the run (outside the 2 % band until its last sample)"


def settling_time(t: np.ndarray, x: np.ndarray, final: float, start: float,
                  band: float = SETTLING_BAND) -> float | None:
    """First time after which ``|x - final| <= band |final - start|`` for good (s); None
    if only the last sample is inside the band (not settled within the run).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (s), increasing.
    x : numpy.ndarray
        The response at ``t``.
    final, start : float
        The value it settles to and the one it starts from (the band is relative to the
        step between them; no step: 0).
    band : float
        Settling band as a fraction of the step (:data:`SETTLING_BAND`, 2 %).
    """
    span = abs(final - start)
    if span == 0:
        return 0.0
    outside = np.nonzero(np.abs(x - final) > band * span)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    if last + 1 >= len(t) - 1:
        return None
    return float(t[last + 1])


def overshoot(x: np.ndarray, final: float, start: float) -> float:
    """Largest excursion beyond the final value, in % of ``|final - start|``.

    Parameters
    ----------
    x : numpy.ndarray
        The response.
    final, start : float
        The final and initial values of the step (no step: 0 %).
    """
    span = final - start
    if span == 0:
        return 0.0
    beyond = np.max(np.sign(span) * (x - final))
    return float(max(beyond, 0.0) / abs(span) * 100.0) + 0.0  # never -0


def step_metrics(t: np.ndarray, x: np.ndarray, final: float, *, x0: float,
                 x_init: float) -> tuple[dict[str, float | None], dict[str, str]]:
    """``overshoot_percent`` and ``settling_time`` of a step from ``x_init`` towards
    ``x0``, and the notes of those that are None: no commanded step (``x0 = x_init``, a
    joint that is only carried along), a run that ends where it started, a run that does
    not settle before its end.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (s).
    x : numpy.ndarray
        The response (a link or joint position) at ``t``.
    final : float
        The run's own final value, which the metrics are measured against.
    x0 : float
        The commanded equilibrium / virtual position ``x_0``.
    x_init : float
        The initial position.
    """
    step = abs(x0 - x_init)
    if step <= NO_STEP * max(1.0, abs(x0), abs(x_init)):
        return ({"overshoot_percent": None, "settling_time": None},
                {"overshoot_percent": NO_STEP_NOTE, "settling_time": NO_STEP_NOTE})
    if abs(final - x_init) < 1e-6 * step:
        return ({"overshoot_percent": None, "settling_time": None},
                {"overshoot_percent": NOT_MOVED_NOTE, "settling_time": NOT_MOVED_NOTE})
    settle = settling_time(t, x, final, x_init)
    out = {"overshoot_percent": overshoot(x, final, x_init), "settling_time": settle}
    return out, ({} if settle is not None else {"settling_time": NOT_SETTLED_NOTE})


def switch_jumps(jumps_ai: np.ndarray, jumps_ia: np.ndarray) -> dict[str, float]:
    """Largest ``|command jump|`` at impedance->admittance and admittance->impedance switches.

    Parameters
    ----------
    jumps_ai, jumps_ia : numpy.ndarray
        Command jumps (N or N m) at the impedance->admittance and the
        admittance->impedance switches of the run (empty: 0).
    """
    ai = float(np.max(np.abs(jumps_ai))) if jumps_ai.size else 0.0
    ia = float(np.max(np.abs(jumps_ia))) if jumps_ia.size else 0.0
    return {"max_switch_jump": max(ai, ia), "switch_jump_impedance_to_admittance": ai,
            "switch_jump_admittance_to_impedance": ia}


def run_metrics(t: np.ndarray, x: np.ndarray, x_ideal: np.ndarray, force: np.ndarray,
                *, x0: float, x_init: float, jumps_ai: np.ndarray,
                jumps_ia: np.ndarray) -> dict:
    """Metrics of a link-position response ``x`` (module doc).

    ``steady_state_error`` is the final position minus the ideal response's final value
    (the ideal's steady state with the same environment; in contact it differs from x_0,
    ``final_error_vs_x0`` gives ``x(T) - x_0``). Overshoot and 2 % settling time are
    measured against the run's own final value; ``rms_vs_ideal`` is the RMS of
    ``x - x_ideal`` over the run; ``peak_force`` the largest ``|F_ext|``. Overshoot and
    settling time are None where undefined (:func:`step_metrics`), with the reason under
    ``metric_notes`` (a dict of metric name to note, present only then).

    Parameters
    ----------
    t : numpy.ndarray
        Output times (s).
    x, x_ideal : numpy.ndarray
        Link position of the run and of the ideal impedance (2.2) at ``t``.
    force : numpy.ndarray
        Contact force ``F_ext`` at ``t`` (N).
    x0, x_init : float
        The commanded position ``x_0`` and the initial position.
    jumps_ai, jumps_ia : numpy.ndarray
        Command jumps at the switches (:func:`switch_jumps`).
    """
    final = float(x[-1])
    step, notes = step_metrics(t, x, final, x0=x0, x_init=x_init)
    out = {
        "steady_state_error": final - float(x_ideal[-1]),
        "final_error_vs_x0": final - x0,
        "final_position": final,
        **step,
        "rms_vs_ideal": float(np.sqrt(np.mean((x - x_ideal) ** 2))),
        "peak_force": float(np.max(np.abs(force))),
    }
    out.update(switch_jumps(jumps_ai, jumps_ia))
    if notes:
        out["metric_notes"] = notes
    return out
