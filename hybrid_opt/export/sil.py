"""Software in the loop: the exported C controller, compiled and run by the simulator.

:func:`load_library` compiles a :class:`~hybrid_opt.export.controller.ControllerExport`'s
``hybrid_controller.c`` (the system compiler, ``-O2 -std=c99``) into a shared library kept
in the per-user cache (keyed by the SHA-256 of the source, the compiler and its flags) and
loads it with :mod:`ctypes` (:class:`ControllerLibrary`: ``hc_init``, ``hc_step``,
``hc_skip``, ``hc_set_reference`` on a state struct of the same layout as the header's).

:func:`simulate_c` runs :func:`hybrid_opt.simulate.simulate` with the sampled step's
kernel replaced (:func:`hybrid_opt.simulate.kernels.substituted`) by :class:`SilKernel`:
per sample the sensor (the plant's positions, velocities and contact force, plus the
run's noise, through the run's delay buffer) feeds ``hc_step`` of the library generated
from the very parameter vectors the simulator resolved, and the plant advances under the
returned command by the simulator's own step with the controller update switched off (the
held command is the C's).  Everything else - initial state, schedule, noise, metrics,
result - is the simulator's, so a SIL run and a Python run are compared array by array.
The kernel also checks, sample by sample, that the C's switching clock (admittance,
reset) is the simulator's.
"""

from __future__ import annotations

import ctypes
import math
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from hybrid_opt.digital.lifted import schedule
from hybrid_opt.export.controller import (
    LIB_NAME,
    NDOF_EXPORT,
    ControllerExport,
    controller_from_vectors,
    render,
)
from hybrid_opt.export.reset_c import ExportError
from hybrid_opt.runtime.cache import atomic_write_bytes, cache_dir, key
from hybrid_opt.runtime.codegen import find_compiler

__all__ = ["ControllerLibrary", "load_library", "SilKernel", "simulate_c", "IMPLEMENTATIONS",
           "SIL_CFLAGS"]

#: ``--controller-impl`` choices
IMPLEMENTATIONS = ("python", "c")
#: flags of the shared library (part of the cache key)
SIL_CFLAGS = ("-O2", "-std=c99", "-shared", "-fPIC")


def _structs(ce: ControllerExport):
    lay = ce.layout
    D = ctypes.c_double

    class Params(ctypes.Structure):
        _fields_ = [("saturation", D), ("force_offset", D * lay.nf)]

    class Measurement(ctypes.Structure):
        _fields_ = [("position", D * lay.nq), ("velocity", D * lay.nq),
                    ("force", D * lay.nf)]

    class Output(ctypes.Structure):
        _fields_ = [("command", D * lay.nu), ("reference", D * lay.nw),
                    ("admittance", ctypes.c_int), ("reset", ctypes.c_int),
                    ("phase", ctypes.c_long)]

    class State(ctypes.Structure):
        _fields_ = [("params", Params), ("reference", D * lay.nw), ("command", D * lay.nu),
                    ("force", D * lay.nf), ("last", D * lay.nm), ("phase", ctypes.c_long),
                    ("pending_reset", ctypes.c_int), ("has_reference", ctypes.c_int)]

    return Params, Measurement, Output, State


class ControllerLibrary:
    """The compiled controller loaded with :mod:`ctypes` (one state, module doc).

    Parameters
    ----------
    path : path-like
        The shared library.
    ce : ControllerExport
        What it was generated from (the sizes of its structs).
    saturation : float
        ``hc_params_t.saturation``.
    force_offset : float or array_like
        ``hc_params_t.force_offset``.
    """

    def __init__(self, path, ce: ControllerExport, *, saturation: float = math.inf,
                 force_offset=0.0) -> None:
        self.path = Path(path)
        self.ce = ce
        self.lib = ctypes.CDLL(str(self.path))
        Params, Measurement, Output, State = _structs(ce)
        self._P, self._M, self._O, self._S = Params, Measurement, Output, State
        for fn, args, res in (("hc_init", [ctypes.POINTER(State), ctypes.POINTER(Params)],
                               ctypes.c_int),
                              ("hc_step", [ctypes.POINTER(State), ctypes.POINTER(Measurement),
                                           ctypes.POINTER(Output)], ctypes.c_int),
                              ("hc_skip", [ctypes.POINTER(State), ctypes.c_long], None),
                              ("hc_reset", [ctypes.POINTER(State)], None),
                              ("hc_set_reference", [ctypes.POINTER(State),
                                                    ctypes.POINTER(ctypes.c_double)], None),
                              ("hc_default_params", [ctypes.POINTER(Params)], None)):
            f = getattr(self.lib, fn)
            f.argtypes, f.restype = args, res
        self.state, self.out, self.meas = State(), Output(), Measurement()
        self._views()
        self.init(saturation, force_offset)

    def init(self, saturation: float = math.inf, force_offset=0.0) -> None:
        """``hc_init`` with these parameters (:class:`ExportError` if refused).

        Parameters
        ----------
        saturation : float
            Bound on the magnitude of each command (N or N m; > 0, ``inf`` for none).
        force_offset : float or array_like
            Sensor bias subtracted from each force reading (N or N m; one value or ``nf``).
        """
        lay = self.ce.layout
        par = self._P()
        par.saturation = float(saturation)
        off = np.broadcast_to(np.asarray(force_offset, float), (lay.nf,))
        for i in range(lay.nf):
            par.force_offset[i] = float(off[i])
        if self.lib.hc_init(ctypes.byref(self.state), ctypes.byref(par)) != 0:
            raise ExportError(f"hc_init refused saturation = {saturation!r}, force offset = "
                              f"{force_offset!r} (saturation must be > 0, offsets finite)")

    def default_params(self) -> tuple[float, np.ndarray]:
        """``hc_default_params``: the header's saturation and force offset."""
        par = self._P()
        self.lib.hc_default_params(ctypes.byref(par))
        return float(par.saturation), np.array(par.force_offset[:])

    def set_reference(self, w) -> None:
        """``hc_set_reference``: the admittance reference ``w`` (``nw`` values, the
        header's ``out->reference`` order) instead of the one taken from the next
        measurement."""
        arr = (ctypes.c_double * self.ce.layout.nw)(*np.ravel(np.asarray(w, float)))
        self.lib.hc_set_reference(ctypes.byref(self.state), arr)

    def reset(self) -> None:
        """``hc_reset``: back to the start of a period (impedance); the reference is taken
        from the next measurement unless set by :meth:`set_reference`."""
        self.lib.hc_reset(ctypes.byref(self.state))

    def skip(self, samples: int) -> None:
        """``hc_skip``: ``samples`` missed samples pass (clock and reference filter advance
        under the held force reading), as when the real-time loop ran late."""
        self.lib.hc_skip(ctypes.byref(self.state), int(samples))

    def step(self, y) -> tuple[int, np.ndarray, np.ndarray, int, int]:
        """``hc_step`` on ``y = [positions, velocities, force]``: ``(status, command,
        reference, admittance, reset)``."""
        self.y[:] = np.asarray(y, dtype=float).ravel()
        status = self.call()
        o = self.out
        return (status, self.command.copy(), self.reference.copy(), int(o.admittance),
                int(o.reset))

    def _views(self) -> None:
        """numpy views of the measurement (``[positions, velocities, force]``, the layout of
        the struct) and of the output's command and reference; a bound ``hc_step``."""
        lay = self.ce.layout
        D = ctypes.c_double
        self.y = np.ctypeslib.as_array((D * lay.nm).from_buffer(self.meas))
        both = np.ctypeslib.as_array((D * (lay.nu + lay.nw)).from_buffer(self.out))
        self.command, self.reference = both[:lay.nu], both[lay.nu:]
        args = (ctypes.byref(self.state), ctypes.byref(self.meas), ctypes.byref(self.out))
        fn = self.lib.hc_step

        def call() -> int:
            return fn(*args)

        self.call = call


def load_library(ce: ControllerExport, *, saturation: float = math.inf, force_offset=0.0,
                 cc: str | None = None) -> ControllerLibrary:
    """Compile (once per source, cached) and load the library of ``ce`` (module doc).

    Parameters
    ----------
    ce : ControllerExport
        The controller to render and compile.
    saturation : float
        Command bound passed to ``hc_init`` (N or N m; ``inf`` for none).
    force_offset : float or array_like
        Force sensor bias passed to ``hc_init`` (N or N m).
    cc : str, optional
        The C compiler; default :func:`find_compiler` (``CC``, then cc/gcc).

    Returns
    -------
    ControllerLibrary
        The loaded library, initialised.

    Raises
    ------
    ExportError
        No C compiler, or the build fails.
    """
    cc = cc or find_compiler()
    if cc is None:
        raise ExportError("--controller-impl c needs a C compiler (set CC or install cc/gcc)")
    header, source = render(ce)
    digest = key(header, source, cc, *SIL_CFLAGS)
    folder = cache_dir("controller")
    lib = folder / f"{LIB_NAME}-{digest[:24]}.so"
    if not lib.is_file():
        with tempfile.TemporaryDirectory(prefix="hybrid-opt-hc-") as tmp:
            (Path(tmp) / f"{LIB_NAME}.h").write_text(header, encoding="utf-8")
            (Path(tmp) / f"{LIB_NAME}.c").write_text(source, encoding="utf-8")
            out = Path(tmp) / "lib.so"
            cmd = [cc, *SIL_CFLAGS, "-o", str(out), f"{LIB_NAME}.c", "-lm"]
            proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=600,
                                  check=False)
            if proc.returncode != 0 or not out.is_file():
                raise ExportError(f"`{' '.join(cmd)}` failed: "
                                  f"{(proc.stderr or proc.stdout).strip()[-500:]}")
            atomic_write_bytes(lib, out.read_bytes())
    return ControllerLibrary(lib, ce, saturation=saturation, force_offset=force_offset)


class _Buffered:
    """A CasADi function called through its buffer API on numpy vectors."""

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self.buf, self.trigger = fun.buffer()
        self.outs = [np.empty(fun.nnz_out(i)) for i in range(fun.n_out())]
        for i, o in enumerate(self.outs):
            self.buf.set_res(i, memoryview(o))
        self.keep: list = []

    def set(self, i: int, a: np.ndarray) -> None:
        a = np.ascontiguousarray(a, dtype=float)
        self.keep.append(a)
        self.buf.set_arg(i, memoryview(a))

    def __call__(self) -> list[np.ndarray]:
        self.trigger()
        return self.outs


class SilKernel:
    """The sampled kernel of a run with the C controller in place of the Python one.

    Parameters
    ----------
    model : str
    sched : Schedule
        The run's switching schedule (its delay the run's sensor delay).
    step : casadi.Function
        The simulator's sampled step without delay (``delay = 0``), whose plant part
        advances the plant under the held command.
    dof : int or None
        Joints of an N-DOF model.
    integration : tuple
        ``(dt, substeps, method)`` of an N-DOF reference.
    sizes : tuple of int
        ``(nq, nw, nu, nf)``: positions, reference states, commands, force components.
    """

    def __init__(self, model: str, sched, step: ca.Function, *, dof: int | None,
                 integration: tuple, sizes: tuple[int, int, int, int]) -> None:
        self.model, self.sched, self.step, self.dof = model, sched, step, dof
        self.integration = integration
        self.nq, self.nw, self.nu, self.nf = sizes
        self.library: ControllerLibrary | None = None

    def _plant(self) -> tuple[ca.Function, ca.Function]:
        """``(z, u, p, s, e) -> (z1, F(z1))`` and ``(z, p, s, e) -> F(z)``: the step's plant
        under a held command, and its contact force."""
        st, nz = self.step, 2 * self.nq
        z, u = ca.MX.sym("z", nz), ca.MX.sym("u", self.nu)
        p, s, e = (ca.MX.sym(nm, st.nnz_in(i)) for nm, i in (("p", 2), ("s", 3), ("e", 4)))
        c = ca.DM.zeros(st.nnz_in(1))  # no update: the held command is the C's
        rest = ca.MX.zeros(self.nw + self.nu + self.nf)
        X1, _ = st(ca.vertcat(z, ca.MX.zeros(self.nw), u, ca.MX.zeros(self.nf)), c, p, s, e)
        z1 = X1[:nz]
        _, y1 = st(ca.vertcat(z1, rest), c, p, s, e)
        _, y0 = st(ca.vertcat(z, rest), c, p, s, e)
        return (ca.Function("sil_plant", [z, u, p, s, e], [z1, y1[self.nu:]]),
                ca.Function("sil_force", [z, p, s, e], [y0[self.nu:]]))

    def run(self, X0: np.ndarray, static: tuple, c: np.ndarray | None = None,
            n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The :meth:`hybrid_opt.simulate.kernels.Accumulator.run` of a SIL run: rows
        ``X_{k+1} = [z, w, u_held, F_held, buffer]`` and ``y_k = [u, F_ext]``.

        Parameters
        ----------
        X0 : numpy.ndarray
            Initial loop state ``[z, w, u_held, F_held, buffer]``.
        static : tuple of numpy.ndarray
            The step's parameter, setting and environment vectors ``(p, s, e)``.
        c : numpy.ndarray
            Per-step inputs ``(steps, nc)``; required (only the sampled step runs), with
            one controller sample per step (column 2 set).
        n : int, optional
            Ignored (the number of steps is ``len(c)``).
        """
        del n
        if c is None:
            raise ExportError("the SIL kernel runs the sampled (mapped) step only")
        if not np.all(c[:, 2] > 0.5):
            raise ExportError("--controller-impl c runs one controller sample per output "
                              "step: give --dt equal to --sample-time")
        p, s, e = (np.ascontiguousarray(a, dtype=float).ravel() for a in static)
        nz, nw, nu, nf = 2 * self.nq, self.nw, self.nu, self.nf
        nm, d = nz + nf, self.sched.delay
        ce = self._export(p, s, e, nz)
        lib = load_library(ce, saturation=float(s[ce.layout.umax]), force_offset=0.0)
        self.library = lib
        X0 = np.asarray(X0, dtype=float).ravel()
        lib.set_reference(X0[nz:nz + nw])
        plant_fun, force_fun = self._plant()
        plant = _Buffered(plant_fun.expand())
        zk, uk = X0[:nz].copy(), np.zeros(nu)
        for i, a in enumerate((zk, uk, p, s, e)):
            plant.set(i, a)  # zk, uk are updated in place below
        f_now = np.array(force_fun(zk, p, s, e)).ravel()
        ring = X0[nz + nw + nu + nf:].reshape(d, nm).copy()  # oldest first at index `head`
        head = 0
        steps = c.shape[0]
        noise = np.ascontiguousarray(c[:, 3:3 + nm])
        xs = np.full((steps, X0.size), np.nan)
        ys = np.full((steps, nu + nf), np.nan)
        clock = np.full((steps, 2), -1.0)
        y, command, reference, out, call = lib.y, lib.command, lib.reference, lib.out, lib.call
        now = np.empty(nm)
        order = [(np.arange(d) + h) % d for h in range(d)]
        a, b, g = nz + nw, nz + nw + nu, nz + nw + nu + nf
        for k in range(steps):
            now[:nz], now[nz:] = zk, f_now
            now += noise[k]
            if d:
                y[:] = ring[head]
                ring[head] = now
                head = head + 1 if head + 1 < d else 0
            else:
                y[:] = now
            if call() != 0:
                break  # a non-finite measurement: the run diverged, the rows stay NaN
            clock[k] = out.admittance, out.reset
            uk[:] = command
            z1, f1 = plant()
            row = xs[k]
            row[:nz], row[nz:a], row[a:b], row[b:g] = z1, reference, command, y[nz:]
            if d:
                row[g:] = ring[order[head]].ravel()
            ys[k, :nu], ys[k, nu:] = command, f_now
            zk[:] = z1
            f_now = f1.copy()
        ran = clock[:, 0] >= 0
        want = (c[:, :2] > 0.5).astype(float)
        bad = np.nonzero(ran & np.any(clock != want, axis=1))[0]
        if bad.size:
            k = int(bad[0])
            raise ExportError(f"SIL: the C switching clock differs from the simulator's at "
                              f"sample {k} (admittance, reset = {clock[k].tolist()} vs "
                              f"{want[k].tolist()})")
        return xs, ys

    def _export(self, p, s, e, nz: int) -> ControllerExport:
        from hybrid_opt import __version__

        meta = {"model": self.model, "version": __version__, "gains": "the simulation's",
                "k_e": float(s[0]), "rho_phi": None, "n_requested": self.sched.n,
                "saturation": math.inf, "force_offset": [0.0] * self.nf}
        if self.dof is not None:
            dt, sub, method = self.integration
            meta |= {"reference_substeps": sub, "reference_method": method}
            return controller_from_vectors(self.model, p, s, None, self.sched, dof=self.dof,
                                           dt=dt, substeps=sub, method=method, meta=meta)
        return controller_from_vectors(self.model, p, s, e[nz * (nz + 2):], self.sched,
                                       meta=meta)


def simulate_c(model: str, *, controller: str = "hybrid", n: float = 0.5,
               delta: float = 0.05, sample_time: float = 0.001, delay: float = 0.0,
               **kw):
    """:func:`hybrid_opt.simulate.simulate` with the exported C controller in the loop
    (module doc); the same arguments.

    Parameters
    ----------
    model : str
        One of :data:`hybrid_opt.export.controller.EXPORT_MODELS`.
    controller : {"hybrid", "impedance"}
        The switched controller, or impedance alone (``n = 0``).
    n, delta : float
        Admittance fraction and switching period (s).
    sample_time : float
        Controller period ``T_s`` (s, > 0; equal to ``dt``).
    delay : float
        Sensor delay (s, whole samples).
    **kw
        The other arguments of :func:`hybrid_opt.simulate.simulate` (``k_e``,
        ``duration``, ``dt``, ``preset``, ``overrides`` ...).

    Returns
    -------
    SimulationResult
        As :func:`hybrid_opt.simulate.simulate`, the controller's commands from the C.

    Raises
    ------
    ExportError
        A model the exporter does not write, a controller other than ``hybrid`` /
        ``impedance``, the continuous mode, ``dt != sample_time``.
    """
    from hybrid_opt.export.controller import EXPORT_MODELS
    from hybrid_opt.simulate import simulate
    from hybrid_opt.simulate.kernels import substituted

    if model not in EXPORT_MODELS:
        raise ExportError(f"--controller-impl c: the controller exporter writes "
                          f"{', '.join(EXPORT_MODELS)}; not {model}")
    if controller not in ("hybrid", "impedance"):
        raise ExportError(f"--controller-impl c runs the hybrid controller (or impedance, "
                          f"n = 0); not {controller}")
    if not sample_time or sample_time <= 0:
        raise ExportError("--controller-impl c needs the sampled mode (--sample-time > 0)")
    dt = kw.get("dt", 0.001)
    if abs(float(dt) - float(sample_time)) > 1e-12 * float(sample_time):
        raise ExportError("--controller-impl c runs one controller sample per output step: "
                          f"give --dt equal to --sample-time (got {dt:g} and {sample_time:g})")
    if kw.get("arm") is not None:
        raise ExportError("--controller-impl c: an arm from a URDF (rigid-ndof-nonlinear) "
                          "is not exported yet")
    sched = schedule(delta, 0.0 if controller == "impedance" else n, sample_time, delay)
    kernels: list[SilKernel] = []

    def factory(kind: str, args: tuple):
        if kind == "sampled":  # (model, dt, substeps, method, delay, exact)
            from hybrid_opt.digital.laws import model_laws
            from hybrid_opt.digital.steps import sampled_step

            laws = model_laws(args[0])
            step = sampled_step(args[0], args[1], args[2], args[3], 0, args[5])
            k = SilKernel(model, sched, step, dof=None, integration=(),
                          sizes=(laws.nz // 2, laws.nw, 1, 1))
        elif kind == "ndof-sampled":  # (model, dof, dt, substeps, method, delay, exact, arm)
            from hybrid_opt.simulate.ndof_steps import sampled_step

            if args[0] not in NDOF_EXPORT:
                raise ExportError(f"--controller-impl c: {args[0]} is not exported yet")
            dof = int(args[1])
            step = sampled_step(args[0], dof, args[2], args[3], args[4], 0, args[6], args[7])
            k = SilKernel(model, sched, step, dof=dof, integration=(args[2], args[3], args[4]),
                          sizes=(dof, 2 * dof, dof, dof))
        else:
            return None
        kernels.append(k)
        return k

    with substituted(factory):
        result = simulate(model, controller=controller, n=n, delta=delta,
                          sample_time=sample_time, delay=delay, **kw)
    if not kernels:
        raise ExportError("--controller-impl c: the run used no sampled controller step")
    return result
