"""The matrix-route engine on a plant it was not written for: the flexible joint at N = 1.

The chapter-5 models (two plant coordinates, auxiliary spring force, measured F_ext, a free
reset state, the controller's model m_hat in the rate condition, different state vectors
per mode) declared here in blocks, test-locally, must give the symbolic engine's matrices
exactly: this exercises every branch of :func:`hybrid_opt.models.ndof.route.derive_matrices`
the rigid models do not (``B_i``, ``B_a``, ``B_ai``, ``K_ai``, ``aux``, ``model_eom``).
"""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.models.ndof.route import Block, DerivationError, MatrixSpec, derive_matrices
from symbolic.model import Reset
from symbolic.numeric import numeric_model


def declare(v, kind, measured, wrong=False):
    m, mh, B, Bt, Km = v["m"], v["m_hat"], v["B"], v["B_theta"], v["K_m"]
    Kp, Kd, KT, KS, Mt, Dt, Kt = (
        v[k] for k in ("K_p", "K_d", "K_T", "K_S", "M_theta", "D_theta", "K_theta")
    )
    ke = v.get("k_e", 0.0)
    KC = 1 / (1 / Kt - 1 / Km)
    DC = Dt
    R = B / Bt
    aux = {"F": lambda s: Km * (s["y"] - s["x"]), "Fdot": lambda s: Km * (s["ydot"] - s["xdot"])}

    def eom(s):
        return np.concatenate(
            [m * s["xddot"] - (s["F"] + s["F_ext"]), B * s["yddot"] + s["F"] - s["F_m"]]
        )

    def eom_model(s):
        return np.concatenate(
            [mh * s["xddot"] - (s["F"] + s["F_ext"]), B * s["yddot"] + s["F"] - s["F_m"]]
        )

    def imp(s):
        return (
            R * (mh / Mt * (-KC * (s["y"] - s["x0"]) - DC * s["ydot"]) + (mh / Mt - 1) * s["F_ext"])
            + (1 - R) * s["F"]
        )

    pd = kind != "flexible-1dof"

    def adm(s):
        track = s["ydot"] - s["xdot_d"] if pd else s["ydot"]
        gain = 1.01 * Kp if wrong else Kp
        return (
            R * (-gain * (s["y"] - s["x_d"]) - Kd * track - KT / Km * s["F"] - KS / Km * s["Fdot"])
            + (1 - R) * s["F"]
        )

    def ref(s):
        return (s["F_ext"] - Dt * s["xdot_d"] - Kt * (s["x_d"] - s["x0"])) / Mt

    Xi = (
        ("e", lambda s: s["x"] - s["x0"]),
        ("edot", lambda s: s["xdot"]),
        ("e_theta", lambda s: s["y"] - s["x0"]),
        ("edot_theta", lambda s: s["ydot"]),
    )
    Xa = Xi + (("e_d", lambda s: s["x_d"] - s["x0"]), ("edot_d", lambda s: s["xdot_d"]))
    return MatrixSpec(
        model_id=kind,
        coords=(Block("x", "xdot", "xddot", 1), Block("y", "ydot", "yddot", 1)),
        reference=(Block("x_d", "xdot_d", "xddot_d", 1),),
        control=("F_m", 1),
        f_ext=("F_ext", 1),
        eom=eom,
        impedance=imp,
        admittance=adm,
        reference_accel=ref,
        states_i=Xi,
        states_a=Xa,
        state_names={},
        environment=None if measured else (lambda s: -ke * (s["x"] - s["x0"])),
        exogenous={"x0": (1, lambda s: np.zeros_like(s["x"]))},
        aux=aux,
        reset=Reset(("force",), ("edot_d",)) if pd else Reset(("force", "force_rate")),
        model_eom=eom_model,
    )


CASES = [("flexible-1dof-pd", False), ("flexible-1dof-measured", True), ("flexible-1dof", False)]


@pytest.mark.parametrize(("kind", "measured"), CASES)
def test_flexible_1dof_in_blocks(kind, measured):
    v, _, mats = numeric_model(kind, preset="5.58", overrides={"m_hat": 3.0})
    got = derive_matrices(declare(v, kind, measured))
    want = {"A_i", "A_a", "S_ai", "S_ia"} | ({"B_ai"} if kind != "flexible-1dof" else set())
    want |= {"B_i", "B_a", "K_ai"} if measured else set()
    assert set(got) == want
    for k, g in got.items():
        assert np.abs(g - mats[k]).max() <= 1e-12 * max(1.0, np.abs(mats[k]).max()), k
    bad = derive_matrices(declare(v, kind, measured, wrong=True))
    assert np.abs(bad["A_a"] - mats["A_a"]).max() > 1e-6


def test_flow_on_a_signal_the_states_lack_is_refused():
    v, _, _ = numeric_model("flexible-1dof-pd", preset="5.58")
    spec = declare(v, "flexible-1dof-pd", False)
    from dataclasses import replace

    leaky = replace(spec, states_a=spec.states_a[:4] + spec.states_a[5:])  # no e_d
    with pytest.raises(DerivationError):
        derive_matrices(leaky)
