"""Parameter presets, named by the thesis equation that prints them.

Values are the printed ones (with their units); parameters a preset leaves out take
the model's defaults, and derived defaults (``K_d = 1.4 sqrt(K_p m)`` ...) are
recomputed from the preset's values, as the thesis defines them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .errors import HybridOptError


@dataclass(frozen=True)
class Preset:
    """A parameter preset named by the thesis equation that prints it: the printed
    ``values``, the models it fits, the parameters it leaves to their rules (``derived``)
    and notes on how the printed values are read.
    """
    name: str
    description: str
    values: dict[str, float]
    models: tuple[str, ...]
    derived: tuple[str, ...] = field(default=())  # recomputed from the values by their rule
    notes: str = ""


RIGID = ("rigid-1dof", "rigid-1dof-convex", "rigid-1dof-pd", "rigid-1dof-measured",
         "rigid-ndof-linear", "rigid-ndof-nonlinear")
FLEXIBLE = ("flexible-1dof", "flexible-1dof-pd", "flexible-1dof-measured",
            "flexible-ndof-linear", "flexible-ndof-nonlinear")

PRESETS: dict[str, Preset] = {
    "2.33": Preset(
        "2.33", "nominal rigid 1-DOF plant (stability maps of 2.7)",
        {"m": 1.0, "K_p": 1e6, "M_theta": 1.0, "K_theta": 100.0},
        RIGID, ("K_d", "D_theta", "m_hat"),
        "K_d = 1.4 sqrt(K_p m) N s/m, D_theta = 1.4 sqrt(K_theta M_theta) N s/m",
    ),
    "2.34": Preset(
        "2.34", "rigid 1-DOF for the simulations of 2.8, with the 80 % mass estimate",
        {"m": 1.0, "m_hat": 0.8, "K_p": 1e6, "M_theta": 0.8, "K_theta": 100.0},
        RIGID, ("K_d", "D_theta"),
        "printed M_theta = 0.8 kept; the text's 'measured m is 80 %' is m_hat = 0.8 m",
    ),
    "3.26": Preset(
        "3.26", "2.33 with the smaller position gain K_p = 1e4 N/m",
        {"m": 1.0, "K_p": 1e4, "M_theta": 1.0, "K_theta": 100.0},
        RIGID, ("K_d", "D_theta", "m_hat"),
    ),
    "5.58": Preset(
        "5.58", "linear flexible joint of 5.1.6",
        {"m": 3.6, "B": 1.5308, "K_m": 22000.0, "K_p": 113580.0, "K_d": 361.2,
         "K_T": 119470.0, "K_S": 3076.4, "M_theta": 3.6344, "B_theta": 0.34017,
         "K_theta": 100.0, "D_theta": 23.872},
        FLEXIBLE, ("m_hat",),
    ),
    "6.5": Preset(
        "6.5", "KUKA-DLR LWR joint (6.5) with the desired impedance (6.6) and gains (6.13)",
        {"m": 3.6, "B": 1.5308, "K_m": 24000.0, "D_m": 12.0, "g_0": 73.0, "K_theta": 100.0,
         "K_p": 6732.78, "K_d": 292.09, "K_T": -0.402, "K_S": -0.00446,
         # (6.6): M_theta = m, D_theta = 1.4 sqrt(K_theta M_theta), B / B_theta = 4.5
         "M_theta": 3.6, "D_theta": 1.4 * (100.0 * 3.6) ** 0.5, "B_theta": 1.5308 / 4.5},
        ("lwr-joint",) + FLEXIBLE, ("m_hat",),
        "M_theta = m, D_theta = 1.4 sqrt(K_theta M_theta), B_theta = B/4.5 (6.6); "
        "flexible models ignore D_m and g_0",
    ),
}


#: preset names -> N-DOF parameter names (a 1-DOF value becomes a multiple of I)
NDOF_ALIASES = {"m": "M", "m_hat": "M_hat"}


class UnknownPresetError(HybridOptError):
    """A preset name that does not exist, or one that does not fit the model."""
    pass


def get_preset(name: str, model_id: str | None = None) -> Preset:
    """The preset ``name``, checked to fit ``model_id`` when given.

    Parameters
    ----------
    name : str
        Thesis equation number of the preset (``"2.33"``).
    model_id : str, optional
        Model it must fit.

    Returns
    -------
    Preset

    Raises
    ------
    UnknownPresetError
        Unknown name (the valid ones listed) or a preset for other models (the fitting
        ones listed).
    """
    if name not in PRESETS:
        raise UnknownPresetError(f"unknown preset {name!r}; valid presets: {', '.join(PRESETS)}")
    preset = PRESETS[name]
    if model_id is not None and model_id not in preset.models:
        fitting = [p for p, v in PRESETS.items() if model_id in v.models]
        raise UnknownPresetError(
            f"preset {name} does not fit model {model_id}; presets for it: "
            f"{', '.join(fitting) or 'none'}"
        )
    return preset
