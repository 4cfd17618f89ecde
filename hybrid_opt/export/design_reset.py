"""The C export of the online reset of any design result, one call per result.

Every design method that produces a reset gain yields ``edot_d = u_h + u_p`` (3.93),
(3.101), (5.151), (6.15) at the switch:

* ``moore-penrose``, ``bounded`` (``K_h``), ``eigen-match`` (``K_ei``, (3.55)) and
  ``robust`` (``K_h``) on the models without a measured force (``*-pd``): ``u_h = K X_i(t_k)``
  and no ``u_p`` (the contact force is a state of the model, not a measured input; the C
  keeps a force argument of one sample with weight 0 so every export has the same call);
* ``gamma``: the combined Moore-Penrose gain (5.111) with the optimal ``gamma(n)`` at each
  ``(n, k_e)`` point (:func:`gamma_gains`);
* the measured-force models (``rigid-1dof-measured``, ``flexible-1dof-measured``):
  :func:`measured_reset_gain` gives ``K_h`` from the one-period map (:func:`hybrid_opt.design.
  measured_reset.homogeneous_gain`) and the causal force weights ``w`` over the
  impedance-phase samples (:func:`hybrid_opt.design.measured_reset.discrete_weights`,
  ``span="impedance"``) at the controller period ``dt``;
* ``kpa``: :func:`export_kpa_reset` (``w = (0, .., 0, K_pa)``, (6.20)).

:func:`export_design_c` writes one result; :func:`export_points_c` a grid, one subfolder
``n=<n>_ke=<k_e>`` per point (the folder itself when there is one point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg

from hybrid_opt.design.context import DesignError
from hybrid_opt.design.kpa import SIM_MODEL, KpaDesign, linear_matrices
from hybrid_opt.design.measured_reset import (
    constant_kpa,
    discrete_weights,
    homogeneous_gain,
    reset_kernels,
)
from hybrid_opt.export.reset_c import ExportError, export_reset_c
from hybrid_opt.runtime.jsonable import float_list

__all__ = ["DEFAULT_DT", "MeasuredResetGain", "measured_reset_gain", "reset_of",
           "gamma_gains", "point_folder", "export_design_c", "export_points_c",
           "export_kpa_reset"]

#: default controller sample time of an exported reset (s), as ``--method kpa``
DEFAULT_DT = 0.0005


@dataclass(frozen=True)
class MeasuredResetGain:
    """Moore-Penrose reset of a measured-force model: ``u = K_h X_i(t_k) + w . F``.

    Attributes
    ----------
    model, desired, delta, n
        As in :class:`hybrid_opt.design.measured_reset.ResetKernels` (the kernels the
        weights are sampled from).
    dt : float
        Controller sample time of the weights (s).
    k_e : float or None
        Recorded only: the force is measured, so neither ``K_h`` nor ``w`` depends on it.
    gamma : float or None
        Passive weight for ``desired="combined"`` (5.111).
    K_h : numpy.ndarray
        ``1 x nx`` homogeneous gain (3.58), (5.96), on ``X_i(t_k)`` (3.93).
    weights : numpy.ndarray
        Force weights over ``F(0), F(dt), .., F(T_i)`` (5.151)-(5.154), the admittance-phase
        force held at ``F(T_i)`` (6.19).
    H_p, k_pa : float
        (5.154) and the constant-force gain ``int F_p + H_p`` (6.19)-(6.20) (``= sum w``).
    spectral_radius_closed, spectral_radius_open : float
        ``rho(A_dis + B_dis K_h)`` and ``rho(A_dis)`` with ``F = 0``.
    params : dict
        The resolved model parameters (name -> value) the reset was designed with.
    """

    model: str
    desired: str
    delta: float
    n: float
    dt: float
    k_e: float | None
    gamma: float | None
    K_h: np.ndarray
    weights: np.ndarray
    H_p: float
    k_pa: float
    spectral_radius_closed: float
    spectral_radius_open: float
    params: dict

    def to_dict(self) -> dict:
        """The JSON row of ``hybrid-opt design MEASURED-MODEL --method moore-penrose``."""
        return {"n": self.n, "k_e": self.k_e, "K_h": float_list(self.K_h.reshape(-1)),
                "weights": float_list(self.weights), "dt": self.dt, "H_p": self.H_p,
                "k_pa": self.k_pa, "spectral_radius_closed": self.spectral_radius_closed,
                "spectral_radius_open": self.spectral_radius_open, "gamma": self.gamma}


def _rho(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def measured_reset_gain(model: str, *, delta: float, n: float, k_e: float | None = None,
                        desired: str | None = None, gamma: float | None = None,
                        dt: float = DEFAULT_DT, preset: str | None = None,
                        **params) -> MeasuredResetGain:
    """The measured-force reset ``u_h + u_p`` at one ``(delta, n)`` (module doc).

    Parameters
    ----------
    model : {"flexible-1dof-measured", "rigid-1dof-measured"}
        Measured-force model.
    delta, n : float
        Period (s) and admittance fraction in ``(0, 1]``.
    k_e : float, optional
        Recorded in the result only (the force is measured).
    desired, gamma, preset, **params
        As :func:`hybrid_opt.design.measured_reset.reset_kernels`.
    dt : float
        Controller sample time; ``(1 - n) delta`` must be a whole multiple of it.

    Returns
    -------
    MeasuredResetGain
    """
    kern = reset_kernels(model, delta=delta, n=n, desired=desired, gamma=gamma,
                         preset=preset, **params)
    w = discrete_weights(kern, dt, span="impedance")
    K = homogeneous_gain(kern)
    M = kern.matrices
    A_dis = M["S_ia"] @ scipy.linalg.expm(M["A_a"] * kern.n * kern.delta) @ M["S_ai"] \
        @ scipy.linalg.expm(M["A_i"] * kern.T_i)  # (2.28)
    closed = A_dis + kern.G.reshape(-1, 1) @ K  # (3.60)
    return MeasuredResetGain(model=model, desired=kern.desired, delta=kern.delta, n=kern.n,
                             dt=float(dt), k_e=None if k_e is None else float(k_e),
                             gamma=kern.gamma, K_h=K, weights=w, H_p=kern.H_p,
                             k_pa=constant_kpa(kern), spectral_radius_closed=_rho(closed),
                             spectral_radius_open=_rho(A_dis), params=dict(kern.params))


def reset_of(result) -> tuple[np.ndarray, np.ndarray, dict]:
    """``(K, w, meta)`` of the online reset ``u = K . X_i(t_k) + w . F`` of a design result.

    Parameters
    ----------
    result : MoorePenroseGain, BoundedGain, EigenMatchGain, RobustRange, RobustMinimax or
        MeasuredResetGain
        One design point.

    Raises
    ------
    ExportError
        A result without a reset gain (a robust design of a model without reset input, a
        gamma sweep: use :func:`gamma_gains`), or a type that has none.
    """
    kind = type(result).__name__
    if isinstance(result, MeasuredResetGain):
        return (np.asarray(result.K_h, float).ravel(), np.asarray(result.weights, float), {
            "u_p_form": "u_p = w . [F(0), F(dt), .., F((1 - n) delta)] (5.151)-(5.154); "
                        "admittance-phase force held at F((1 - n) delta) (6.19)",
            "dt": result.dt, "H_p": result.H_p, "k_pa": result.k_pa})
    gain = getattr(result, "K_ei", None) if kind == "EigenMatchGain" else getattr(
        result, "K_h", None)
    if gain is None or kind not in ("MoorePenroseGain", "BoundedGain", "EigenMatchGain",
                                    "RobustRange", "RobustMinimax"):
        what = "no reset gain" if kind in ("RobustRange", "RobustMinimax") else \
            "no online reset"
        raise ExportError(f"--export-c: a {kind} result has {what} to export")
    return (np.asarray(gain, float).ravel(), np.zeros(1), {
        "u_p_form": "none: the contact force is a state of the model, not a measured input "
                    "(one force sample of weight 0)"})


def gamma_gains(r, *, preset: str | None = None) -> list:
    """The combined Moore-Penrose gains (5.111) at the optimal ``gamma(n)`` of a gamma sweep,
    one per ``(n, k_e)`` point, ``n``-major (feasible ``n`` only).

    Parameters
    ----------
    r : hybrid_opt.design.gamma.OptimalGamma
        The gamma sweep.
    preset : str, optional
        The preset it was designed at.
    """
    from hybrid_opt.design.moore_penrose import moore_penrose_gain

    out = []
    feasible = getattr(r, "feasible", None)
    for i, nv in enumerate(r.n):
        if feasible is not None and not bool(feasible[i]) or not math.isfinite(r.gamma[i]):
            continue
        for kv in r.k_e:
            out.append(moore_penrose_gain(r.model, delta=r.delta, n=float(nv), k_e=float(kv),
                                          desired="combined", gamma=float(r.gamma[i]),
                                          preset=preset, **r.params))
    return out


def export_design_c(result, out_dir, *, name: str = "hybrid_reset",
                    method: str | None = None) -> list[Path]:
    """Write the online reset of one design result as standalone C + harness.

    Parameters
    ----------
    result
        A design point (:func:`reset_of`).
    out_dir : path-like
        Folder (created; its parent must exist), as
        :func:`hybrid_opt.export.reset_c.export_reset_c`.
    name : str
        C function name.
    method : str, optional
        Design method recorded in the metadata.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    K, w, meta = reset_of(result)
    info = {"model": result.model, "method": method, "delta": float(result.delta),
            "n": float(result.n), "k_e": getattr(result, "k_e", None),
            "desired": getattr(result, "desired", None), **meta}
    return export_reset_c(out_dir, K, w, name=name, meta=info)


def point_folder(result) -> str:
    """Subfolder name of one grid point: ``n=<n>_ke=<k_e>`` (``%g``)."""
    ke = getattr(result, "k_e", None)
    return f"n={float(result.n):g}" + ("" if ke is None else f"_ke={float(ke):g}")


def export_points_c(results, out_dir, *, method: str | None = None) -> list[Path]:
    """:func:`export_design_c` of each point: ``out_dir`` itself for one point, else one
    subfolder :func:`point_folder` per point (``out_dir`` created; its parent must exist).

    Parameters
    ----------
    results : sequence
        Design points (:func:`reset_of` of each).
    out_dir : path-like
        Folder (created; its parent must exist).
    method : str, optional
        Design method recorded in the metadata.
    """
    results = list(results)
    if not results:
        raise ExportError("--export-c: no design point to export")
    for r in results:
        reset_of(r)  # every point checked before anything is written
    if len(results) == 1:
        return export_design_c(results[0], out_dir, method=method)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ExportError(f"--export-c: {str(out)!r} exists and is not a folder")
    if not out.resolve().parent.is_dir():
        raise ExportError(f"--export-c: the parent folder of {str(out)!r} does not exist")
    names = [point_folder(r) for r in results]
    if len(set(names)) != len(names):
        raise DesignError("--export-c: two grid points share a folder name")
    try:
        out.mkdir(exist_ok=True)
    except OSError as exc:
        raise ExportError(f"--export-c: cannot create {str(out)!r}: {exc}") from None
    files: list[Path] = []
    for r, sub in zip(results, names, strict=True):
        files += export_design_c(r, out / sub, method=method)
    return files


def export_kpa_reset(r: KpaDesign, out_dir: str | Path, *, dt: float = 0.0005,
                     **params) -> list[Path]:
    """Write the online reset ``qdot_d = u_h + u_p`` of a K_pa design as standalone C.

    ``u_h = K_h X_i(t_k)`` (the design's Moore-Penrose gain) and ``u_p = K_pa F(t_k + (1 -
    n) delta)`` (6.20): the force weights of :func:`hybrid_opt.export.reset_c.
    export_reset_c` are all zero but the last, ``K_pa``.  The ZOH kernel weights of the
    linear design model (5.151)-(5.154) at the controller period ``dt`` are stored in the
    metadata (``kernel_weights_zoh``) for comparison.

    Parameters
    ----------
    r : KpaDesign
        Result of :func:`optimal_kpa`.
    out_dir : path-like
        Output folder (created; its parent must exist).
    dt : float
        Controller sample time in s (> 0).
    **params
        The model parameter overrides the design was made with.

    Returns
    -------
    list of pathlib.Path
        The files written (C source, header, harness, Makefile, metadata).
    """
    from hybrid_opt.design.measured_reset import discrete_weights
    from hybrid_opt.export.reset_c import export_reset_c

    if not (math.isfinite(dt) and dt > 0):
        raise DesignError(f"dt must be a finite number > 0, got {dt:g}")
    kern, _ = linear_matrices(r.desired, r.gamma if r.desired == "combined" else None,
                               r.n, r.delta, r.preset, params)
    w_kernel = discrete_weights(kern, dt, span="impedance")
    w = np.zeros_like(w_kernel)
    w[-1] = r.k_pa  # (6.20): u_p = K_pa F(t_k + T_i)
    return export_reset_c(out_dir, np.array(r.K_h), w, meta={
        "model": SIM_MODEL, "method": "kpa", "desired": r.desired, "n": r.n,
        "delta": r.delta, "dt": dt, "k_pa": r.k_pa, "k_pa_model": r.k_pa_model,
        "u_p_form": "u_p = K_pa F(t_k + (1 - n) delta) (6.20): last weight K_pa",
        "kernel_weights_zoh": w_kernel.tolist()})
