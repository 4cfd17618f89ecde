"""Verdicts and reasons for the printed entries that differ from the derivation.

Keys are ``(model, equation, entry)``. Each reason says how we know which side is
right: dimensions, a special case (N = 1, m = M_theta), or the independent check the
test suite runs on every derived matrix (the raw plant and control laws integrated
numerically, and the control force evaluated across the switch).
"""

RAW = "the derived entry is confirmed by integrating the raw plant and laws (tests)"
SIGN_D = ("sign: the admittance ODE (2.10)/(3.28) has +D_theta edot_d on its left side, so "
          "the entry is -D_theta/M_theta; the printed + would make the reference unstable "
          "(4.20) prints the same row with the correct sign")
KT = ("dimensions: K_T K_m^-1 F = K_T (y - x) (5.24 read literally, K_T in N/m by 5.58), so "
      "its coefficient is K_T; K_T K_m^-1 is dimensionless and cannot be added to K_m")
KS = ("dimensions: K_S K_m^-1 Fdot = K_S (ydot - xdot), coefficient K_S (N s/m); "
      "K_S K_m^-1 has units of s and cannot stand beside K_d")
AI1 = ("the e-coefficient of B_d yddot = M M_theta^-1 (-K_c e_theta - D_c edot_theta) "
       "+ (M M_theta^-1 - 1)F_ext - F with F = K_m(e_theta - e), F_ext = -k_e e is "
       "K_m - (M M_theta^-1 - 1)k_e: printed has a stray M M_theta^-1 on K_m and the wrong "
       "sign on k_e; equal only at m = M_theta; " + RAW)
AI3 = ("the e_theta-coefficient is -(M M_theta^-1 K_c + K_m)/B_d: K_m comes from the spring "
       "force F, which (5.5) does not scale by M M_theta^-1; printed equals derived only at "
       "m = M_theta; " + RAW)
AI4 = ("(5.5) damps the motor with D_c = D_theta (5.21), so the entry is "
       "-B_d^-1 M M_theta^-1 D_theta; K_d is the admittance's motor gain and does not appear "
       "in the impedance law")
A21 = ("sign: M xddot = K_m(y - x) - k_e(x - x_0) gives -(K_m + k_e)/M; the printed "
       "-(K_m - k_e)/M makes the environment push the wrong way (A_i of (5.39) prints +)")
S11 = ("misplaced term: the (M M_theta^-1 - 1)F_ext term of F_i (5.5) with F_ext = -k_e e "
       "multiplies e, so -(M M_theta^-1 - 1)k_e/K_p belongs in s11, not s13; " + RAW)
S13 = ("misplaced term: the k_e term belongs in s11 (it multiplies e = x - x_0, "
       "F_ext = -k_e e); with it removed the entry agrees; " + RAW)
MEAS_I43 = ("missing factor: (5.5) gives -(M M_theta^-1 K_c + K_m)/B_d; printed drops "
            "M M_theta^-1 on K_c (equal only at m = M_theta)")
MEAS_I44 = ("(5.5) damps the motor with D_c = D_theta: entry -B_d^-1 M M_theta^-1 D_theta; "
            "printed K_d (the admittance gain) and drops M M_theta^-1")
B_I2 = ("the link equation M xddot = F + F_ext (5.1) gives 1/M; 1/M_theta would be the "
        "rigid desired impedance; equal only at m = M_theta")
B_I4 = ("dimensions: the F_ext term enters B_d yddot, so the entry is "
        "(M M_theta^-1 - 1)/B_d (1/kg); the printed entry is dimensionless")

REASONS: dict[tuple[str, str, str], tuple[str, str]] = {
    ("rigid-1dof", "2.23", "edot_d"): (
        "thesis-typo",
        "missing 1/m: K_d xddot with xddot = (F_i + F_ext)/m (2.5) is K_d (F_i + F_ext)/m; "
        "dimensions: K_d (F_i + F_ext)/K_p as printed is in N s, not m/s; with /m restored "
        "(and F_1 read as F_i) the relation agrees with rows 4 of S_ai, i.e. s21, s22 of "
        "(2.25), which agree with the derivation",
    ),
    ("rigid-1dof-pd", "3.36", "A_a[4,4]"): ("thesis-typo", SIGN_D),
    ("rigid-1dof-measured", "3.63", "A_i[2,2]"): (
        "thesis-typo",
        "dimensions: [2,2] multiplies edot, so it is -D_theta/M_theta (1/s); "
        "K_theta/M_theta has units 1/s^2 (3.33 prints D_theta correctly)",
    ),
    ("rigid-1dof-measured", "3.67", "A_a[4,4]"): ("thesis-typo", SIGN_D),
    ("rigid-1dof-measured", "3.77", "S_11"): (
        "ocr-artefact",
        "dimensions: K_theta M M_theta/K_p has units kg^2; the inverse on M_theta was lost "
        "(3.42 and 3.43 print M M_theta^-1); with it restored the entry agrees",
    ),
    ("rigid-1dof-measured", "3.78", "S_12"): (
        "ocr-artefact",
        "dimensions: D_theta M M_theta/K_p is not dimensionless-compatible with K_d/K_p; "
        "the inverse on M_theta was lost (3.43 prints it); with it restored the entry agrees",
    ),
    ("rigid-ndof-linear", "4.19", "A_i[4,4]"): ("thesis-typo", SIGN_D),
    ("rigid-ndof-linear", "4.26", "S_12"): (
        "thesis-typo",
        "factor order: K_p^-1(tau_i + K_d edot) contributes -K_p^-1 M M_theta^-1 D_theta; "
        "printed D_theta M M_theta^-1 is equal for N = 1 but differs for non-commuting "
        "2x2 and 3x3 matrices (exact check at random SPD matrices)",
    ),
    ("rigid-ndof-linear", "4.27", "S_21"): (
        "thesis-typo",
        "sign and a missing k_e: differentiating (4.21) gives "
        "+K_p^-1 M M_theta^-1 D_theta M_theta^-1 (K_theta + k_e); printed has -... K_theta; "
        "its N = 1 case contradicts s21 of (2.25), which agrees with the derivation",
    ),
    ("flexible-1dof", "5.40", "A_i1"): ("thesis-typo", AI1),
    ("flexible-1dof", "5.39", "A_i[4,3]"): ("thesis-typo", AI3),
    ("flexible-1dof", "5.39", "A_i[4,4]"): ("thesis-typo", AI4),
    ("flexible-1dof", "5.43", "A_a[2,1]"): ("thesis-typo", A21),
    ("flexible-1dof", "5.44", "A_a1"): ("thesis-typo", KT),
    ("flexible-1dof", "5.45", "A_a2"): ("thesis-typo", KS),
    ("flexible-1dof", "5.46", "A_a3"): ("thesis-typo", KT),
    ("flexible-1dof", "5.47", "A_a4"): ("thesis-typo", KS),
    ("flexible-1dof", "5.53", "s11"): ("thesis-typo", S11),
    ("flexible-1dof", "5.53", "s13"): ("thesis-typo", S13),
    ("flexible-1dof", "5.53", "s21"): (
        "thesis-typo",
        "d/dt of (5.49) gives K_p^-1[G(K_m - (M M_theta^-1 - 1)k_e)/B_d + K_S(K_m + k_e)/M] "
        "with G = K_d + K_S - M D_theta/M_theta; printed -K_p^-1 K_T is (part of) the edot "
        "coefficient: s21 and s22 are swapped and s22's k_e term is lost; " + RAW
        + " and by continuity of dF_m/dt across the switch",
    ),
    ("flexible-1dof", "5.53", "s22"): (
        "thesis-typo",
        "the edot coefficient of edot_d is -K_p^-1(K_T + (M M_theta^-1 - 1)k_e), the same as "
        "s11; the printed expression is the e coefficient (s21) with K_m in place of "
        "K_m - (M M_theta^-1 - 1)k_e; checked by continuity of dF_m/dt across the switch",
    ),
    ("flexible-1dof", "5.53", "s24"): (
        "thesis-typo",
        "the k_e term is misplaced as in s13 (it multiplies e, not e_theta); without it the "
        "entry agrees; checked by continuity of dF_m/dt across the switch",
    ),
    ("flexible-1dof-pd", "5.66", "A_i1"): ("thesis-typo", AI1),
    ("flexible-1dof-pd", "5.65", "A_i[4,3]"): ("thesis-typo", AI3),
    ("flexible-1dof-pd", "5.65", "A_i[4,4]"): ("thesis-typo", AI4),
    ("flexible-1dof-pd", "5.69", "A_a[2,1]"): ("thesis-typo", A21),
    ("flexible-1dof-pd", "5.70", "A_a1"): ("thesis-typo", KT),
    ("flexible-1dof-pd", "5.71", "A_a2"): ("thesis-typo", KS),
    ("flexible-1dof-pd", "5.72", "A_a3"): ("thesis-typo", KT),
    ("flexible-1dof-pd", "5.73", "A_a4"): ("thesis-typo", KS),
    ("flexible-1dof-pd", "5.80", "s11"): ("thesis-typo", S11),
    ("flexible-1dof-pd", "5.80", "s13"): ("thesis-typo", S13),
    ("flexible-1dof-pd", "5.90", "A_des1"): ("thesis-typo", "A_des (5.89) is A_i (5.65): " + AI1),
    ("flexible-1dof-pd", "5.89", "A_des[4,3]"): ("thesis-typo", "A_des (5.89) is A_i: " + AI3),
    ("flexible-1dof-pd", "5.89", "A_des[4,4]"): ("thesis-typo", "A_des (5.89) is A_i: " + AI4),
    ("flexible-1dof-measured", "5.114", "A_i[4,3]"): ("thesis-typo", MEAS_I43),
    ("flexible-1dof-measured", "5.114", "A_i[4,4]"): ("thesis-typo", MEAS_I44),
    ("flexible-1dof-measured", "5.115", "B_i[2,1]"): ("thesis-typo", B_I2),
    ("flexible-1dof-measured", "5.115", "B_i[4,1]"): ("thesis-typo", B_I4),
    ("flexible-1dof-measured", "5.118", "A_a1"): ("thesis-typo", KT),
    ("flexible-1dof-measured", "5.119", "A_a2"): ("thesis-typo", KS),
    ("flexible-1dof-measured", "5.120", "A_a3"): ("thesis-typo", KT),
    ("flexible-1dof-measured", "5.121", "A_a4"): ("thesis-typo", KS),
    ("flexible-1dof-measured", "5.117", "A_a[6,5]"): (
        "thesis-typo",
        "the reference ODE is the desired impedance (5.4) with inertia M_theta; (5.117) prints "
        "the link mass M (as does (5.28)) while (5.43) and (5.69) print M_theta; equal only "
        "at m = M_theta",
    ),
    ("flexible-1dof-measured", "5.117", "A_a[6,6]"): (
        "thesis-typo",
        "as A_a[6,5]: the desired inertia M_theta, not the link mass M",
    ),
    ("flexible-1dof-measured", "5.136", "A_des[4,3]"): (
        "thesis-typo", "A_des (5.136) is the ideal passive impedance, A_i of (5.114): " + MEAS_I43
    ),
    ("flexible-1dof-measured", "5.136", "A_des[4,4]"): (
        "thesis-typo", "A_des (5.136) is A_i of (5.114): " + MEAS_I44
    ),
    ("flexible-1dof-measured", "5.137", "B_des[2,1]"): ("thesis-typo", B_I2),
    ("flexible-1dof-measured", "5.137", "B_des[4,1]"): ("thesis-typo", B_I4),
}

ALIAS_NOTES: dict[tuple[str, str, str], str] = {
    ("rigid-1dof", "2.22", "e_d"): "agrees with row 3 of S_ai, F_i from (2.7), F_ext = -k_e e",
    ("rigid-1dof", "2.25", "s11"): "agrees, reading the printed K_e as k_e",
    ("rigid-1dof", "2.25", "s21"): "agrees (the OCR shows M_{theta} as text)",
    ("rigid-1dof-pd", "3.42", "S_11"): (
        "agrees, reading the undefined M_d as M_theta (the admittance inertia, as in 2.12)"
    ),
    ("rigid-ndof-linear", "4.25", "S_11"): (
        "agrees, reading the printed scalar 1 in (M M_theta^-1 - 1) as I (4.28 prints I)"
    ),
    ("flexible-1dof", "5.53", "s23"): "agrees (B_d read as B_theta, K_c as (5.16))",
}

_ROWS_2_21 = ("(2.21) prints only rows 1-2 of A_a; rows 3-4 are the admittance ODE (2.10), "
              "lost in the text")
#: cells a printed matrix lacks: (model, equation, entry) -> (matrix, row, col, verdict, reason)
MISSING: dict[tuple[str, str, str], tuple[str, int, int, str, str]] = {
    ("rigid-1dof", "2.21", f"A_a[{r},{c}]"): ("A_a", r, c, "ocr-artefact", _ROWS_2_21)
    for r in (3, 4)
    for c in (1, 2, 3, 4)
}
