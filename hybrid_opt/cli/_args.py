"""Argument helpers shared by the command modules: the parser class, ``--set NAME=VALUE``,
value SPECs and ``LO:HI`` ranges, ``--delta`` and output-folder checks, the executor options.

A SPEC is a number (``0.5``), a comma list (``0,0.5,1``) or ``start:stop:count``
(``count`` points including both ends) with an optional ``:log`` for log spacing
(``1:1e7:200:log``).  Values are parsed with :func:`float`, never evaluated.  Every
malformed value is a :class:`~symbolic.errors.HybridOptError` with a one-line message
naming the option.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence

import numpy as np

from hybrid_opt.cli._parser import Parser, SpecError, UsageError
from symbolic.errors import HybridOptError

__all__ = ["UsageError", "SpecError", "Parser", "MAX_COUNT", "parse_set", "check_dof_option",
           "model_params", "parse_spec",
           "parse_range", "parse_pair", "parse_ke_count", "parse_bounds", "number_or_list",
           "numbers", "check_delta", "check_outputs", "executor_from", "refuse_unused",
           "sampled_options", "stiffness_values"]

#: largest ``count`` of a ``start:stop:count`` SPEC
MAX_COUNT = 10_000_000


def parse_set(items: Sequence[str] | None) -> dict[str, object]:
    """``NAME=VALUE`` pairs; VALUE is a number, comma-separated numbers (the diagonal of an
    N-DOF model's matrix) or a JSON list (a matrix for N-DOF models)."""
    out: dict[str, object] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise UsageError(f"--set expects NAME=VALUE, got {item!r}")
        text = text.strip()
        try:
            if text.startswith("["):
                value = json.loads(text)
            elif "," in text:
                value = [float(v) for v in text.split(",")]
            else:
                value = float(text)
        except ValueError:
            what = ("a number, comma-separated numbers (a diagonal) or a JSON matrix"
                    if text.startswith("[") or "," in text else "a number")
            raise UsageError(f"--set {name}: {text!r} is not {what}") from None
        if isinstance(value, list):
            try:
                value = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise UsageError(f"--set {name}: {text!r} is not a numeric matrix") from None
        out[name] = value
    return out


def check_dof_option(args) -> None:
    """``--dof`` only for the N-DOF models (one line, exit 2, otherwise)."""
    from symbolic.models import NDOF, check_model_id

    if getattr(args, "dof", None) is not None and args.model not in NDOF:
        check_model_id(args.model)  # an unknown model is named as such
        raise UsageError(f"--dof applies to the N-DOF models only, not {args.model}")


def model_params(args) -> dict[str, object]:
    """The model parameters of a command line: ``--set`` pairs and ``--dof`` as ``dof``."""
    check_dof_option(args)
    params = parse_set(args.set)
    if getattr(args, "dof", None) is not None:
        params["dof"] = args.dof
    return params


def _num(text: str, what: str) -> float:
    try:
        v = float(text.strip())
    except ValueError:
        raise SpecError(f"{what}: {text.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise SpecError(f"{what}: {text.strip()!r} is not a finite number")
    return v


def parse_spec(text: str, what: str = "SPEC") -> np.ndarray:
    """Values of a SPEC: ``x``, ``a,b,c`` or ``start:stop:count[:log]``.

    Parameters
    ----------
    text : str
        The SPEC.
    what : str
        Name used in error messages (``--n``, ``--ke``).

    Returns
    -------
    numpy.ndarray
        1-D float array (not empty).

    Raises
    ------
    SpecError
        Empty or malformed SPEC, ``count < 1`` or above :data:`MAX_COUNT`, log spacing
        with a non-positive end.
    """
    s = (text or "").strip()
    if not s:
        raise SpecError(f"{what}: empty SPEC (give a number, a comma list or start:stop:count)")
    if ":" in s:
        parts = s.split(":")
        log = parts[-1].strip().lower() == "log"
        if log:
            parts = parts[:-1]
        if len(parts) != 3:
            raise SpecError(f"{what}: {s!r} is not start:stop:count[:log]")
        a, b = _num(parts[0], what), _num(parts[1], what)
        try:
            count = int(parts[2].strip())
        except ValueError:
            raise SpecError(f"{what}: count {parts[2].strip()!r} is not an integer") from None
        if not 1 <= count <= MAX_COUNT:
            raise SpecError(f"{what}: count must be in 1..{MAX_COUNT}, got {count}")
        if log:
            if a <= 0 or b <= 0:
                raise SpecError(f"{what}: log spacing needs start and stop > 0, got {s!r}")
            return np.geomspace(a, b, count)
        return np.linspace(a, b, count)
    items = s.split(",")
    if any(not it.strip() for it in items):
        raise SpecError(f"{what}: {s!r} has an empty item")
    return np.array([_num(it, what) for it in items], dtype=float)


def parse_range(text: str, what: str = "--ke-range") -> tuple[float, float]:
    """``LO:HI`` with ``0 <= LO < HI`` (finite)."""
    s = (text or "").strip()
    parts = s.split(":")
    if len(parts) != 2:
        raise SpecError(f"{what}: expected LO:HI, got {s!r}")
    lo, hi = _num(parts[0], what), _num(parts[1], what)
    if lo < 0 or not hi > lo:
        raise SpecError(f"{what}: need 0 <= LO < HI, got {s!r}")
    return lo, hi


def parse_pair(text: str, flag: str) -> tuple[float, float]:
    """``LO:HI`` with finite ``0 <= LO < HI`` (the robust design's ranges and bounds)."""
    parts = (text or "").split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SpecError(f"{flag}: {text!r} is not LO:HI") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise SpecError(f"{flag}: need finite 0 <= LO < HI, got {text!r}")
    return lo, hi


def parse_ke_count(text: str, default_count: int) -> tuple[tuple[float, float], int]:
    """``--ke-range LO:HI[:COUNT]`` of a common Lyapunov certificate: finite ``0 <= LO <
    HI`` and ``2 <= COUNT <= 500`` (default ``default_count``)."""
    parts = (text or "").split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
        count = int(parts[2]) if len(parts) == 3 else default_count
    except ValueError:
        raise SpecError(f"--ke-range: {text!r} is not LO:HI[:COUNT]") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi) or not 2 <= count <= 500:
        raise SpecError(f"--ke-range: need finite 0 <= LO < HI and 2 <= COUNT <= 500, got "
                        f"{text!r}")
    return (lo, hi), count


def parse_bounds(text: str, flag: str, error: type[HybridOptError]) -> tuple[float, float]:
    """``LO:HI`` of two finite numbers with ``LO < HI`` (signs free: the K_pa interval)."""
    parts = text.split(":")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise error(f"{flag} must be LO:HI (two numbers), got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise error(f"{flag} must have finite LO < HI, got {text!r}")
    return lo, hi


def number_or_list(text: str) -> float | tuple[float, ...]:
    """A number, or comma-separated numbers (one per joint of an N-DOF model)."""
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expects a number or comma-separated numbers, "
                                         f"got {text!r}") from None
    return vals[0] if len(vals) == 1 else vals


def numbers(text: str | None, flag: str, count: int | None = None) -> tuple[float, ...]:
    """Comma-separated numbers (exactly ``count`` of them if given)."""
    if text is None:
        return ()
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"{flag} expects comma-separated numbers, got {text!r}") from None
    if count is not None and len(vals) != count:
        raise UsageError(f"{flag} expects {count} comma-separated numbers, got {text!r}")
    return vals


def check_delta(delta: float, *, finite: bool = True, unit: bool = True,
                error: type[HybridOptError] = SpecError) -> float:
    """``--delta``: a number > 0 (and finite unless ``finite=False``); returned unchanged.

    The message reads ``--delta must be [a finite number] > 0[ (the period in s)], got D``.
    """
    if not delta > 0 or (finite and not math.isfinite(delta)):
        what = "a finite number > 0" if finite else "> 0"
        raise error(f"--delta must be {what}{' (the period in s)' if unit else ''}, "
                    f"got {delta:g}")
    return delta


def check_outputs(args, flags: Sequence[str] = ("json", "csv", "plot"),
                  error: type[HybridOptError] = SpecError) -> None:
    """Before any computation: every output file can be written (``-`` and ``/dev/stdout``:
    standard output; not a folder, its folder exists and takes a new file,
    :func:`hybrid_opt.runtime.outputs.output_problem`) and ``--plot`` has a known image
    format."""
    from hybrid_opt.runtime.outputs import is_stdout, output_problem

    to_stdout = [f"--{f.replace('_', '-')}" for f in flags
                 if isinstance(getattr(args, f, None), str) and is_stdout(getattr(args, f))]
    if len(to_stdout) > 1:
        raise error(f"{' and '.join(to_stdout)} both go to standard output; give one a file")
    for flag in flags:
        path = getattr(args, flag, None)
        if path is None or not isinstance(path, str):  # --json alone (check, models): a flag
            continue
        problem = output_problem(path)
        if problem is not None:
            raise error(f"--{flag.replace('_', '-')}: {problem}")
    plot = getattr(args, "plot", None) if "plot" in flags else None
    if plot:
        from hybrid_opt.figures import check_plot_path

        check_plot_path(plot)


def executor_from(args) -> dict:
    """``executor``, ``scheduler`` and ``workers`` from ``--scheduler`` / ``--workers``:
    Dask with a scheduler, in this process with one worker, else a local pool."""
    executor = "dask" if args.scheduler is not None else (
        "serial" if args.workers == 1 else "pool")
    return {"executor": executor, "scheduler": args.scheduler, "workers": args.workers}


def refuse_unused(args, names: Sequence[str], message: str,
                  error: type[HybridOptError] | None = None) -> None:
    """A one-line error ``--flag MESSAGE`` for the first of the options ``names`` given."""
    if error is None:
        from hybrid_opt.design import DesignError as error
    for name in names:
        if getattr(args, name, None) is not None:
            raise error(f"--{name.replace('_', '-')} {message}")


def sampled_options(args, n0: float) -> dict:
    """``--sample-time`` / ``--delay`` as the API's keywords (``sample_time``, ``delay``),
    checked against the whole-sample schedule at the first ``n``; ``{}`` for the
    continuous analysis."""
    ts, td = getattr(args, "sample_time", None), getattr(args, "delay", None)
    if ts is None and td is None:
        return {}
    if ts is None:
        raise SpecError("--delay needs --sample-time: the delay is a whole number of "
                        "controller samples")
    if not ts > 0:
        raise SpecError(f"--sample-time must be > 0 (s), got {ts:g}")
    td = 0.0 if td is None else td
    from hybrid_opt.digital.lifted import schedule

    try:
        schedule(args.delta, float(n0), ts, td)
    except HybridOptError as exc:
        raise SpecError(f"--sample-time/--delay: {exc}") from None
    return {"sample_time": float(ts), "delay": float(td)}


def stiffness_values(args, *, plot_needs_ke: bool = True) -> np.ndarray | None:
    """``--ke`` as an array, or None where the model has no stiffness (``lwr-joint``):
    refused when missing for a model that has one, or given to one that has not."""
    from hybrid_opt.models.loop import has_stiffness

    if args.ke is None:
        if plot_needs_ke and getattr(args, "plot", None):
            raise SpecError("--plot draws an (n, k_e) map and needs --ke")
        if has_stiffness(args.model):
            raise SpecError(f"--ke is required for {args.model} (SPEC of k_e values in N/m)")
        return None
    kes = parse_spec(args.ke, "--ke")
    if not has_stiffness(args.model):
        raise SpecError(f"{args.model} has no environment stiffness; omit --ke")
    return kes
