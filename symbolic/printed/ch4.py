"""Chapter 4 (rigid N-DOF): block matrices as printed in (4.19)-(4.66).

Models ``rigid-ndof-linear`` (section 4.1) and ``rigid-ndof-nonlinear`` (section 4.2).
Rows and columns are 1-based N x N *block* indices in the state order
(e, edot, e_d, edot_d); ``I`` is the identity block and ``0`` a zero block.  The
expressions are block formulas over noncommutative N x N matrices, in printed order.

Transcribed entry by entry exactly as the thesis prints them (typos included): this is
check data, never used for numbers.
"""

from symbolic.printed.entry import PrintedEntry

# Fields, positionally: model, equation, entry, matrix, row, col, printed[, note].
_RIGID_NDOF_LINEAR = "rigid-ndof-linear"
_RIGID_NDOF_NONLINEAR = "rigid-ndof-nonlinear"

CH4: list[PrintedEntry] = [
    # ===== rigid-ndof-linear =====
    # (4.19) A_i
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[1,1]", "A_i", 1, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[1,2]", "A_i", 1, 2, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[1,3]", "A_i", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[1,4]", "A_i", 1, 4, "0"),
    PrintedEntry(
        _RIGID_NDOF_LINEAR, "4.19", "A_i[2,1]", "A_i", 2, 1, "-M_theta**-1*(K_theta + k_e)"
    ),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[2,2]", "A_i", 2, 2, "-M_theta**-1*D_theta"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[2,3]", "A_i", 2, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[2,4]", "A_i", 2, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[3,1]", "A_i", 3, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[3,2]", "A_i", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[3,3]", "A_i", 3, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[3,4]", "A_i", 3, 4, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[4,1]", "A_i", 4, 1, "-M_theta**-1*k_e"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[4,2]", "A_i", 4, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[4,3]", "A_i", 4, 3, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.19", "A_i[4,4]", "A_i", 4, 4, "M_theta**-1*D_theta"),
    # (4.20) A_a
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[1,1]", "A_a", 1, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[1,2]", "A_a", 1, 2, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[1,3]", "A_a", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[1,4]", "A_a", 1, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[2,1]", "A_a", 2, 1, "-M**-1*(K_p + k_e)"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[2,2]", "A_a", 2, 2, "-M**-1*K_d"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[2,3]", "A_a", 2, 3, "M**-1*K_p"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[2,4]", "A_a", 2, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[3,1]", "A_a", 3, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[3,2]", "A_a", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[3,3]", "A_a", 3, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[3,4]", "A_a", 3, 4, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[4,1]", "A_a", 4, 1, "-M_theta**-1*k_e"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[4,2]", "A_a", 4, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[4,3]", "A_a", 4, 3, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.20", "A_a[4,4]", "A_a", 4, 4, "-M_theta**-1*D_theta"),
    # (4.23)-(4.28) S_ai = [[I, 0], [S, 0]]
    PrintedEntry(
        _RIGID_NDOF_LINEAR,
        "4.23",
        "S_ai[1,1]",
        "S_ai",
        1,
        1,
        "I",
        note=(
            "printed as S_ai = [[I, 0], [S, 0]] in 2N x 2N super-blocks with S = [[S_11, "
            "S_12], [S_21, S_22]] (4.24); transcribed as 4x4 N x N blocks"
        ),
    ),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[1,2]", "S_ai", 1, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[1,3]", "S_ai", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[1,4]", "S_ai", 1, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[2,1]", "S_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[2,2]", "S_ai", 2, 2, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[2,3]", "S_ai", 2, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[2,4]", "S_ai", 2, 4, "0"),
    PrintedEntry(
        _RIGID_NDOF_LINEAR,
        "4.25",
        "S_11",
        "S_ai",
        3,
        1,
        "I - K_p**-1*(M*M_theta**-1 - 1)*k_e - K_p**-1*M*M_theta**-1*K_theta",
        note=(
            "printed scalar 1 inside (M M_theta^{-1} - 1) where the identity is meant; kept as 1"
        ),
    ),
    PrintedEntry(
        _RIGID_NDOF_LINEAR,
        "4.26",
        "S_12",
        "S_ai",
        3,
        2,
        "K_p**-1*K_d - K_p**-1*D_theta*M*M_theta**-1",
    ),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[3,3]", "S_ai", 3, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[3,4]", "S_ai", 3, 4, "0"),
    PrintedEntry(
        _RIGID_NDOF_LINEAR,
        "4.27",
        "S_21",
        "S_ai",
        4,
        1,
        (
            "-K_p**-1*K_d*M_theta**-1*(K_theta + k_e) - "
            "K_p**-1*M*M_theta**-1*D_theta*M_theta**-1*K_theta"
        ),
    ),
    PrintedEntry(
        _RIGID_NDOF_LINEAR,
        "4.28",
        "S_22",
        "S_ai",
        4,
        2,
        (
            "I - K_p**-1*(M*M_theta**-1 - I)*k_e - K_p**-1*M*M_theta**-1*K_theta - "
            "K_p**-1*K_d*M_theta**-1*D_theta + "
            "K_p**-1*M*M_theta**-1*D_theta*M_theta**-1*D_theta"
        ),
        note="printed over two lines in (4.28)",
    ),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[4,3]", "S_ai", 4, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.23", "S_ai[4,4]", "S_ai", 4, 4, "0"),
    # (4.30) S_ia = [[I, 0], [0, I]]
    PrintedEntry(
        _RIGID_NDOF_LINEAR,
        "4.30",
        "S_ia[1,1]",
        "S_ia",
        1,
        1,
        "I",
        note=(
            "printed as [[I, 0], [0, I]] in 2N x 2N super-blocks; transcribed as the "
            "4x4-block identity"
        ),
    ),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[1,2]", "S_ia", 1, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[1,3]", "S_ia", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[1,4]", "S_ia", 1, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[2,1]", "S_ia", 2, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[2,2]", "S_ia", 2, 2, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[2,3]", "S_ia", 2, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[2,4]", "S_ia", 2, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[3,1]", "S_ia", 3, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[3,2]", "S_ia", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[3,3]", "S_ia", 3, 3, "I"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[3,4]", "S_ia", 3, 4, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[4,1]", "S_ia", 4, 1, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[4,2]", "S_ia", 4, 2, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[4,3]", "S_ia", 4, 3, "0"),
    PrintedEntry(_RIGID_NDOF_LINEAR, "4.30", "S_ia[4,4]", "S_ia", 4, 4, "I"),
    # ===== rigid-ndof-nonlinear =====
    # (4.49) A_i
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[1,1]", "A_i", 1, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[1,2]", "A_i", 1, 2, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[1,3]", "A_i", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[1,4]", "A_i", 1, 4, "0"),
    PrintedEntry(
        _RIGID_NDOF_NONLINEAR, "4.49", "A_i[2,1]", "A_i", 2, 1, "-M_theta**-1*(K_theta + k_e)"
    ),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[2,2]", "A_i", 2, 2, "-M_theta**-1*D_theta"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[2,3]", "A_i", 2, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[2,4]", "A_i", 2, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[3,1]", "A_i", 3, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[3,2]", "A_i", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[3,3]", "A_i", 3, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[3,4]", "A_i", 3, 4, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[4,1]", "A_i", 4, 1, "-M_theta**-1*k_e"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[4,2]", "A_i", 4, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[4,3]", "A_i", 4, 3, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.49", "A_i[4,4]", "A_i", 4, 4, "-M_theta**-1*D_theta"),
    # (4.52)-(4.56) A_a
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[1,1]", "A_a", 1, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[1,2]", "A_a", 1, 2, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[1,3]", "A_a", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[1,4]", "A_a", 1, 4, "0"),
    PrintedEntry(
        _RIGID_NDOF_NONLINEAR, "4.53", "A_a1", "A_a", 2, 1, "-(M_theta**-1*k_e + M_d**-1*K_p)"
    ),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.54", "A_a2", "A_a", 2, 2, "-M_d**-1*K_d"),
    PrintedEntry(
        _RIGID_NDOF_NONLINEAR, "4.55", "A_a3", "A_a", 2, 3, "M_d**-1*K_p - M_theta**-1*K_theta"
    ),
    PrintedEntry(
        _RIGID_NDOF_NONLINEAR, "4.56", "A_a4", "A_a", 2, 4, "M_d**-1*K_d - M_theta**-1*D_theta"
    ),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[3,1]", "A_a", 3, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[3,2]", "A_a", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[3,3]", "A_a", 3, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[3,4]", "A_a", 3, 4, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[4,1]", "A_a", 4, 1, "-M_theta**-1*k_e"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[4,2]", "A_a", 4, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[4,3]", "A_a", 4, 3, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.52", "A_a[4,4]", "A_a", 4, 4, "-M_theta**-1*D_theta"),
    # (4.64) S_ai = [[I, 0], [I, 0]]
    PrintedEntry(
        _RIGID_NDOF_NONLINEAR,
        "4.64",
        "S_ai[1,1]",
        "S_ai",
        1,
        1,
        "I",
        note=(
            "printed as S_ai = [[I, 0], [I, 0]] in 2N x 2N super-blocks; transcribed as 4x4 N "
            "x N blocks"
        ),
    ),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[1,2]", "S_ai", 1, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[1,3]", "S_ai", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[1,4]", "S_ai", 1, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[2,1]", "S_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[2,2]", "S_ai", 2, 2, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[2,3]", "S_ai", 2, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[2,4]", "S_ai", 2, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[3,1]", "S_ai", 3, 1, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[3,2]", "S_ai", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[3,3]", "S_ai", 3, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[3,4]", "S_ai", 3, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[4,1]", "S_ai", 4, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[4,2]", "S_ai", 4, 2, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[4,3]", "S_ai", 4, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.64", "S_ai[4,4]", "S_ai", 4, 4, "0"),
    # (4.66) S_ia = [[I, 0], [0, I]]
    PrintedEntry(
        _RIGID_NDOF_NONLINEAR,
        "4.66",
        "S_ia[1,1]",
        "S_ia",
        1,
        1,
        "I",
        note=(
            "printed as [[I, 0], [0, I]] in 2N x 2N super-blocks; transcribed as the "
            "4x4-block identity"
        ),
    ),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[1,2]", "S_ia", 1, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[1,3]", "S_ia", 1, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[1,4]", "S_ia", 1, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[2,1]", "S_ia", 2, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[2,2]", "S_ia", 2, 2, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[2,3]", "S_ia", 2, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[2,4]", "S_ia", 2, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[3,1]", "S_ia", 3, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[3,2]", "S_ia", 3, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[3,3]", "S_ia", 3, 3, "I"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[3,4]", "S_ia", 3, 4, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[4,1]", "S_ia", 4, 1, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[4,2]", "S_ia", 4, 2, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[4,3]", "S_ia", 4, 3, "0"),
    PrintedEntry(_RIGID_NDOF_NONLINEAR, "4.66", "S_ia[4,4]", "S_ia", 4, 4, "I"),
]
