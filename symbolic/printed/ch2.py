"""Chapter 2 (rigid 1-DOF, model ``rigid-1dof``): matrices and the reset relations
(2.22)-(2.23) as printed in (2.18)-(2.26).

Transcribed entry by entry exactly as the thesis prints them (typos included): this is
check data, never used for numbers.
"""

from symbolic.printed.entry import PrintedEntry

# Fields, positionally: model, equation, entry, matrix, row, col, printed[, note].
_RIGID_1DOF = "rigid-1dof"

CH2: list[PrintedEntry] = [
    # ===== rigid-1dof =====
    # (2.18) A_i
    PrintedEntry(_RIGID_1DOF, "2.18", "A_i[1,1]", "A_i", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF, "2.18", "A_i[1,2]", "A_i", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF, "2.18", "A_i[2,1]", "A_i", 2, 1, "-(K_theta + k_e)/M_theta"),
    PrintedEntry(_RIGID_1DOF, "2.18", "A_i[2,2]", "A_i", 2, 2, "-D_theta/M_theta"),
    # (2.21) A_a
    PrintedEntry(
        _RIGID_1DOF,
        "2.21",
        "A_a[1,1]",
        "A_a",
        1,
        1,
        "0",
        note=(
            "matrix printed with only 2 of its 4 rows (rows 1-2); rows 3-4 (the e_d, edot_d "
            "dynamics) are not printed in (2.21)"
        ),
    ),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[1,2]", "A_a", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[1,3]", "A_a", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[1,4]", "A_a", 1, 4, "0"),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[2,1]", "A_a", 2, 1, "-(K_p + k_e)/m"),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[2,2]", "A_a", 2, 2, "-K_d/m"),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[2,3]", "A_a", 2, 3, "K_p/m"),
    PrintedEntry(_RIGID_1DOF, "2.21", "A_a[2,4]", "A_a", 2, 4, "0"),
    # (2.22)-(2.23) the reset of e_d, edot_d at the switch (rows 3-4 of S_ai as relations
    # in e, edot, F_i, Fdot_i, F_ext; col 0: the whole row)
    PrintedEntry(
        _RIGID_1DOF, "2.22", "e_d", "S_ai", 3, 0, "e + 1/K_p*(F_i + K_d*edot)",
        note="printed after x_d = x + (F_i + K_d xdot)/K_p from (2.9)",
    ),
    PrintedEntry(
        _RIGID_1DOF, "2.23", "edot_d", "S_ai", 4, 0, "edot + 1/K_p*(Fdot_i + K_d*(F_1 + F_ext))",
        note=("printed after xdot_d = xdot + (Fdot_i + K_d xddot)/K_p; the force is printed "
              "F_1 (read as F_i)"),
    ),
    # (2.24)-(2.25) S_ai = [I; S]
    PrintedEntry(
        _RIGID_1DOF,
        "2.24",
        "S_ai[1,1]",
        "S_ai",
        1,
        1,
        "1",
        note=(
            "S_ai = [I; S] (4x2): rows 1-2 are the printed I (2x2 identity), rows 3-4 are S = "
            "[[s11, s12], [s21, s22]] from (2.25)"
        ),
    ),
    PrintedEntry(_RIGID_1DOF, "2.24", "S_ai[1,2]", "S_ai", 1, 2, "0"),
    PrintedEntry(_RIGID_1DOF, "2.24", "S_ai[2,1]", "S_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF, "2.24", "S_ai[2,2]", "S_ai", 2, 2, "1"),
    PrintedEntry(
        _RIGID_1DOF,
        "2.25",
        "s11",
        "S_ai",
        3,
        1,
        "1 - K_e/K_p*(m/M_theta - 1) - K_theta/K_p*m/M_theta",
        note="printed with capital K_e (k_e elsewhere); kept as K_e",
    ),
    PrintedEntry(_RIGID_1DOF, "2.25", "s12", "S_ai", 3, 2, "K_d/K_p - D_theta/K_p*m/M_theta"),
    PrintedEntry(
        _RIGID_1DOF,
        "2.25",
        "s21",
        "S_ai",
        4,
        1,
        "-m/M_theta*(K_theta + k_e)/K_p*(K_d/m - D_theta/M_theta)",
        note="OCR shows the last denominator as literal M_{theta}; transcribed as M_theta",
    ),
    PrintedEntry(
        _RIGID_1DOF,
        "2.25",
        "s22",
        "S_ai",
        4,
        2,
        (
            "1 - k_e/K_p*(m/M_theta - 1) - D_theta/M_theta*(K_d/K_p - D_theta/K_p*m/M_theta) "
            "- K_theta/K_p*m/M_theta"
        ),
    ),
    # (2.26) S_ia = [I 0]
    PrintedEntry(
        _RIGID_1DOF,
        "2.26",
        "S_ia[1,1]",
        "S_ia",
        1,
        1,
        "1",
        note="printed as [I 0]; text: 0 is the 2x2 matrix of zeros",
    ),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[1,2]", "S_ia", 1, 2, "0"),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[1,3]", "S_ia", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[1,4]", "S_ia", 1, 4, "0"),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[2,1]", "S_ia", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[2,2]", "S_ia", 2, 2, "1"),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[2,3]", "S_ia", 2, 3, "0"),
    PrintedEntry(_RIGID_1DOF, "2.26", "S_ia[2,4]", "S_ia", 2, 4, "0"),
]
