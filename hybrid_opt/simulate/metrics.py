"""Performance metrics of one run against the ideal response (2.2) / (5.4) / (6.12)."""

from __future__ import annotations

import numpy as np

SETTLING_BAND = 0.02


def settling_time(t: np.ndarray, x: np.ndarray, final: float, start: float,
                  band: float = SETTLING_BAND) -> float:
    """First time after which ``|x - final| <= band |final - start|`` for good (s)."""
    span = abs(final - start)
    if span == 0:
        return 0.0
    outside = np.nonzero(np.abs(x - final) > band * span)[0]
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[min(last + 1, len(t) - 1)])


def overshoot(x: np.ndarray, final: float, start: float) -> float:
    """Largest excursion beyond the final value, in % of ``|final - start|``."""
    span = final - start
    if span == 0:
        return 0.0
    beyond = np.max(np.sign(span) * (x - final))
    return float(max(beyond, 0.0) / abs(span) * 100.0)


def switch_jumps(jumps_ai: np.ndarray, jumps_ia: np.ndarray) -> dict[str, float]:
    """Largest ``|command jump|`` at impedance->admittance and admittance->impedance switches."""
    ai = float(np.max(np.abs(jumps_ai))) if jumps_ai.size else 0.0
    ia = float(np.max(np.abs(jumps_ia))) if jumps_ia.size else 0.0
    return {"max_switch_jump": max(ai, ia), "switch_jump_impedance_to_admittance": ai,
            "switch_jump_admittance_to_impedance": ia}


def run_metrics(t: np.ndarray, x: np.ndarray, x_ideal: np.ndarray, force: np.ndarray,
                *, x0: float, x_init: float, jumps_ai: np.ndarray,
                jumps_ia: np.ndarray) -> dict[str, float]:
    """Metrics of a link-position response ``x`` (module doc).

    ``steady_state_error`` is the final position minus the ideal response's final value
    (the ideal's steady state with the same environment; in contact it differs from x_0,
    ``final_error_vs_x0`` gives ``x(T) - x_0``). Overshoot and 2 % settling time are
    measured against the run's own final value; ``rms_vs_ideal`` is the RMS of
    ``x - x_ideal`` over the run; ``peak_force`` the largest ``|F_ext|``.
    """
    final = float(x[-1])
    out = {
        "steady_state_error": final - float(x_ideal[-1]),
        "final_error_vs_x0": final - x0,
        "final_position": final,
        "overshoot_percent": overshoot(x, final, x_init),
        "settling_time": settling_time(t, x, final, x_init),
        "rms_vs_ideal": float(np.sqrt(np.mean((x - x_ideal) ** 2))),
        "peak_force": float(np.max(np.abs(force))),
    }
    out.update(switch_jumps(jumps_ai, jumps_ia))
    return out
