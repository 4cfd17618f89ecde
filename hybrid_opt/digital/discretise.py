"""Exact zero-order-hold discretisation of the sampled loop's plant and reference.

Under a command ``u`` held over one sample ``T_s`` the linear(ised) plant
``zdot = A z + B u + c`` moves exactly as ``z(T_s) = Phi z + Gamma [u; 1]``, from the
augmented matrix exponential (Van Loan) ``expm([[A, B, c], [0, 0, 0]] T_s) = [[Phi, Gamma],
[0, I]]``; the controller's reference ODE ``wdot = A_r w + b_r F + c_r`` (2.10), (5.28),
(6.12) moves exactly in the same way under the held force reading ``F``: the ZOH
discretisation a real admittance filter runs. :func:`sample_vector` packs both into the
``e`` input of :func:`hybrid_opt.digital.steps.sampled_step`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from hybrid_opt.digital.laws import model_laws
from hybrid_opt.digital.steps import plant_linearisation, reference_linearisation


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Gamma)`` of ``xdot = a x + b u`` with ``u`` held over ``dt`` (Van Loan).

    Parameters
    ----------
    a : numpy.ndarray
        ``nx x nx`` state matrix, or a stack ``(K, nx, nx)``.
    b : numpy.ndarray
        ``nx x nu`` input matrix, or a stack ``(K, nx, nu)`` (each with its ``a``).
    dt : float
        Hold time in seconds (the sample time).

    Returns
    -------
    tuple of numpy.ndarray
        ``Phi = e^(a dt)`` (``nx x nx``) and ``Gamma = int_0^dt e^(a t) dt b`` (``nx x nu``),
        read off the exponential of the augmented matrix ``[[a, b], [0, 0]] dt``.
    """
    b = np.asarray(b, dtype=float)
    nx, nu = b.shape[-2:]
    aug = np.zeros(b.shape[:-2] + (nx + nu, nx + nu))
    aug[..., :nx, :nx] = a
    aug[..., :nx, nx:] = b
    e = scipy.linalg.expm(aug * dt)
    return e[..., :nx, :nx], e[..., :nx, nx:]


def zoh_discretisation(a: np.ndarray, b: np.ndarray, c0: np.ndarray, dt: float) -> np.ndarray:
    """``e = [Phi, Gamma]`` (column-major) of ``zdot = a z + b u + c0`` with ``u`` held over
    ``dt``: ``z(dt) = Phi z + Gamma [u; 1]``, from the augmented matrix exponential
    ``expm([[a, b, c0], [0, 0, 0]] dt) = [[Phi, Gamma], [0, I]]`` (applied by
    :func:`hybrid_opt.digital.steps.zoh_apply`).

    Parameters
    ----------
    a : numpy.ndarray
        ``nz x nz`` plant matrix.
    b : numpy.ndarray
        ``nz x nu`` input matrix.
    c0 : numpy.ndarray
        ``nz`` (or ``nz x 1``) constant term.
    dt : float
        Hold time (s).
    """
    nz = a.shape[0]
    phi, gam = zoh(a, np.column_stack([np.reshape(b, (nz, -1)), np.reshape(c0, (nz, 1))]), dt)
    return np.concatenate([phi.ravel(order="F"), gam.ravel(order="F")])


def zoh_discretisation_stack(a: np.ndarray, b: np.ndarray, c0: np.ndarray,
                             dt: float) -> np.ndarray:
    """:func:`zoh_discretisation` of stacks ``a (K, nz, nz)``, ``b (K, nz, nu)``,
    ``c0 (K, nz, 1)`` in one batched ``expm`` of the distinct ones: the ``e`` vectors as
    rows ``(K, ...)``.

    Parameters
    ----------
    a, b, c0 : numpy.ndarray
        Stacks of the plant, input and constant terms, one per row.
    dt : float
        Hold time (s).
    """
    K, nz = a.shape[0], a.shape[1]
    gam = np.concatenate([b.reshape(K, nz, -1), c0.reshape(K, nz, 1)], axis=2)
    m = nz + gam.shape[2]
    aug = np.zeros((K, m, m))
    aug[:, :nz, :nz] = a
    aug[:, :nz, nz:] = gam
    uniq, inv = np.unique(aug.reshape(K, -1), axis=0, return_inverse=True)
    phi = scipy.linalg.expm(uniq.reshape(-1, m, m) * dt)[np.ravel(inv), :nz]
    return np.concatenate([phi[:, :, :nz].transpose(0, 2, 1).reshape(K, -1),
                           phi[:, :, nz:].transpose(0, 2, 1).reshape(K, -1)], axis=1)


def reference_discretisation(model: str, p: np.ndarray, dt: float) -> np.ndarray:
    """``[Phi_r, Gamma_r]`` (column-major) of the reference ODE under a force held over
    ``dt`` (module doc).

    Parameters
    ----------
    model : str
        Model id (its reference ODE, (2.10), (5.28), (6.12)).
    p : numpy.ndarray
        Parameter vector of the model's laws.
    dt : float
        Hold time (s).
    """
    a, b, c0 = (np.array(m, dtype=float) for m in reference_linearisation(model)(p))
    return zoh_discretisation(a, b, c0, dt)


def plant_matrices(model: str, z: np.ndarray, p: np.ndarray,
                   s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, c)`` of the plant with the spring environment linearised at ``z``
    (:func:`hybrid_opt.digital.steps.plant_linearisation`).

    Parameters
    ----------
    model : str
        Model id.
    z : numpy.ndarray
        Plant state of the linearisation.
    p, s : numpy.ndarray
        Parameter and simulation vectors (:mod:`hybrid_opt.digital.steps`).
    """
    a, b, c0 = plant_linearisation(model)(z, 0.0, p, s)
    return np.array(a, dtype=float), np.array(b, dtype=float), np.array(c0, dtype=float)


def sample_vector(model: str, z: np.ndarray, p: np.ndarray, s: np.ndarray, dt: float,
                  exact: bool) -> np.ndarray:
    """The ``e`` input of the sampled step: the plant's ZOH ``[Phi, Gamma]`` linearised at
    ``z`` (zeros unless ``exact``: a Runge-Kutta plant), then the reference's exact
    ``[Phi_r, Gamma_r]``.

    Parameters
    ----------
    model : str
        Model id.
    z : numpy.ndarray
        Plant state of the linearisation.
    p, s : numpy.ndarray
        Parameter and simulation vectors.
    dt : float
        Sample time (s).
    exact : bool
        Whether the plant is advanced exactly (linear plant) or by Runge-Kutta.
    """
    laws = model_laws(model)
    nz = laws.nz
    if exact:
        plant = zoh_discretisation(*plant_matrices(model, z, p, s), dt)
    else:
        plant = np.zeros(nz * (nz + 2))
    return np.concatenate([plant, reference_discretisation(model, p, dt)])
