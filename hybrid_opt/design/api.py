"""The switching-gain designs, one call each for the continuous or the digital loop.

``sample_time=None`` (the default) designs on the continuous one-period map ``A_dis``
(2.28) as the thesis does; a number designs on the digital loop's lifted map ``Phi``
(:mod:`hybrid_opt.digital.lifted`: zero-order hold at ``sample_time``, sensor ``delay`` in
whole samples) and returns the digital design beside the continuous design applied to
``Phi``.  These are the functions :mod:`hybrid_opt.design` and :mod:`hybrid_opt` export;
the modules they dispatch to hold the algorithms.
"""

from __future__ import annotations

from hybrid_opt.design import gamma as continuous_gamma
from hybrid_opt.design import kpa as continuous_kpa
from hybrid_opt.design import moore_penrose as continuous_mp
from hybrid_opt.design.digital import arm_gain as digital_arm
from hybrid_opt.design.digital import gamma as digital_gamma
from hybrid_opt.design.digital import kpa as digital_kpa
from hybrid_opt.design.digital import moore_penrose as digital_mp
from hybrid_opt.design.digital import robust as digital_robust
from hybrid_opt.design.robust import range as continuous_robust

__all__ = ["moore_penrose_gain", "optimal_gamma", "optimal_kpa", "robust_range"]


def _digital(sample_time: float | None, delay: float | None) -> bool:
    return sample_time is not None or delay is not None


def _loop(sample_time: float | None, delay: float | None) -> dict:
    if sample_time is None:
        from hybrid_opt.digital.lifted import LiftedInputError

        raise LiftedInputError("delay needs sample_time: the sensor delay is a whole number "
                               "of controller samples (give sample_time > 0)")
    return {"sample_time": sample_time, "delay": 0.0 if delay is None else delay}


def moore_penrose_gain(model, *, sample_time: float | None = None, delay: float | None = None,
                       **kwargs):
    """Moore-Penrose switching gain ``K_h`` (3.56)-(3.60), (5.94)-(5.111), continuous or
    digital.

    Parameters
    ----------
    model : str
        Model id (``rigid-1dof-pd``, ``flexible-1dof-pd``, ``rigid-ndof-linear``, ...).
    sample_time, delay : float, optional
        The digital loop (s; the delay a whole number of samples): the gain on ``Phi``
        (:func:`hybrid_opt.design.digital.moore_penrose.digital_moore_penrose_gain`; for
        ``rigid-ndof-linear`` and ``flexible-ndof-linear``
        :func:`hybrid_opt.design.digital.arm_gain.arm_digital_gain`, with the arm's
        keywords ``dof``, ``ke_shape``, ``robot`` ...). Default: the continuous design
        (:func:`hybrid_opt.design.moore_penrose.moore_penrose_gain`).
    **kwargs
        ``delta``, ``n``, ``k_e``, ``desired``, ``gamma``, ``preset`` and parameter
        overrides, as for the continuous design.

    Returns
    -------
    MoorePenroseGain, DigitalGain or ArmDigitalGain
        Each gives its JSON by ``to_dict()``.
    """
    if _digital(sample_time, delay) and model in digital_arm.ARM_DIGITAL_MODELS:
        return digital_arm.arm_digital_gain(model, **_loop(sample_time, delay), **kwargs)
    if _digital(sample_time, delay):
        return digital_mp.digital_moore_penrose_gain(model, **_loop(sample_time, delay),
                                                     **kwargs)
    return continuous_mp.moore_penrose_gain(model, **kwargs)


def optimal_gamma(model="flexible-1dof-pd", *, sample_time: float | None = None,
                  delay: float | None = None, **kwargs):
    """Optimal weight ``gamma(n)`` of the combined gain (5.111), continuous or digital.

    Parameters
    ----------
    model : str
        ``"flexible-1dof-pd"``.
    sample_time, delay : float, optional
        The digital loop (s): ``gamma(n)`` on ``Phi``
        (:func:`hybrid_opt.design.digital.gamma.digital_optimal_gamma`); default the
        continuous design (:func:`hybrid_opt.design.gamma.optimal_gamma`).
    **kwargs
        ``delta``, ``n``, ``k_e``, ``preset`` and the NLP options, as for the continuous
        design.

    Returns
    -------
    OptimalGamma or DigitalGamma
    """
    if _digital(sample_time, delay):
        kwargs = {k: v for k, v in kwargs.items()
                  if k not in ("executor", "scheduler", "workers")}
        return digital_gamma.digital_optimal_gamma(model, **_loop(sample_time, delay),
                                                   **kwargs)
    return continuous_gamma.optimal_gamma(model, **kwargs)


def optimal_kpa(*, sample_time: float | None = None, delay: float | None = None, **kwargs):
    """The measured-force gain ``K_pa`` of (6.20) for ``lwr-joint``, continuous or digital.

    Parameters
    ----------
    sample_time, delay : float, optional
        The digital loop (s): ``K_pa`` on ``Phi``
        (:func:`hybrid_opt.design.digital.kpa.digital_kpa`); default the simulation design
        (:func:`hybrid_opt.design.kpa.optimal_kpa`).
    **kwargs
        ``desired``, ``gamma``, ``n``, ``delta``, ``environments``, ``bounds``, ... as for the
        continuous design.

    Returns
    -------
    KpaDesign or DigitalKpa
    """
    if _digital(sample_time, delay):
        return digital_kpa.digital_kpa(**_loop(sample_time, delay), **kwargs)
    return continuous_kpa.optimal_kpa(**kwargs)


def robust_range(model="rigid-1dof-pd", *, sample_time: float | None = None,
                 delay: float | None = None, **kwargs):
    """One fixed reset gain (and ``n``) for the widest stable ``k_e`` range, continuous or
    digital.

    Parameters
    ----------
    model : str
        ``"rigid-1dof-pd"`` or ``"flexible-1dof-pd"``.
    sample_time, delay : float, optional
        The digital loop (s): the range on ``Phi``
        (:func:`hybrid_opt.design.digital.robust.digital_robust_range`, one ``n``); default
        the continuous design (:func:`hybrid_opt.design.robust.range.robust_range`).
    **kwargs
        As for the design called.

    Returns
    -------
    RobustRange or DigitalRobust
    """
    if _digital(sample_time, delay):
        return digital_robust.digital_robust_range(model, **_loop(sample_time, delay),
                                                   **kwargs)
    return continuous_robust.robust_range(model, **kwargs)
