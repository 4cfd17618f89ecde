"""Chapter 3 (rigid 1-DOF variants): matrices as printed in (3.23)-(3.84).

Models ``rigid-1dof-convex`` (section 3.2), ``rigid-1dof-pd`` (section 3.5) and
``rigid-1dof-measured`` (section 3.6).

Transcribed entry by entry exactly as the thesis prints them (typos included): this is
check data, never used for numbers.
"""

from symbolic.printed.entry import PrintedEntry

# Fields, positionally: model, equation, entry, matrix, row, col, printed[, note].
_RIGID_1DOF_CONVEX = "rigid-1dof-convex"
_RIGID_1DOF_PD = "rigid-1dof-pd"
_RIGID_1DOF_MEASURED = "rigid-1dof-measured"

CH3: list[PrintedEntry] = [
    # ===== rigid-1dof-convex =====
    # (3.23)-(3.25) A
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[1,1]", "A", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[1,2]", "A", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[1,3]", "A", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[1,4]", "A", 1, 4, "0"),
    PrintedEntry(
        _RIGID_1DOF_CONVEX,
        "3.24",
        "A_1",
        "A",
        2,
        1,
        "-(n*(K_p + k_e)/m + (1 - n)*(K_theta + k_e)/M_theta)",
    ),
    PrintedEntry(
        _RIGID_1DOF_CONVEX, "3.25", "A_2", "A", 2, 2, "-(n*K_d/m + (1 - n)*D_theta/M_theta)"
    ),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[2,3]", "A", 2, 3, "n*K_p/m"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[2,4]", "A", 2, 4, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[3,1]", "A", 3, 1, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[3,2]", "A", 3, 2, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[3,3]", "A", 3, 3, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[3,4]", "A", 3, 4, "1"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[4,1]", "A", 4, 1, "-k_e/M_theta"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[4,2]", "A", 4, 2, "0"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[4,3]", "A", 4, 3, "-K_theta/M_theta"),
    PrintedEntry(_RIGID_1DOF_CONVEX, "3.23", "A[4,4]", "A", 4, 4, "-D_theta/M_theta"),
    # ===== rigid-1dof-pd =====
    # (3.33) A_i
    PrintedEntry(_RIGID_1DOF_PD, "3.33", "A_i[1,1]", "A_i", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.33", "A_i[1,2]", "A_i", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF_PD, "3.33", "A_i[2,1]", "A_i", 2, 1, "-M_theta**-1*(K_theta + k_e)"),
    PrintedEntry(_RIGID_1DOF_PD, "3.33", "A_i[2,2]", "A_i", 2, 2, "-M_theta**-1*D_theta"),
    # (3.36) A_a
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[1,1]", "A_a", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[1,2]", "A_a", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[1,3]", "A_a", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[1,4]", "A_a", 1, 4, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[2,1]", "A_a", 2, 1, "-M**-1*(K_p + k_e)"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[2,2]", "A_a", 2, 2, "-M**-1*K_d"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[2,3]", "A_a", 2, 3, "M**-1*K_p"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[2,4]", "A_a", 2, 4, "M**-1*K_d"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[3,1]", "A_a", 3, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[3,2]", "A_a", 3, 2, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[3,3]", "A_a", 3, 3, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[3,4]", "A_a", 3, 4, "1"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[4,1]", "A_a", 4, 1, "-M_theta**-1*k_e"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[4,2]", "A_a", 4, 2, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[4,3]", "A_a", 4, 3, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_1DOF_PD, "3.36", "A_a[4,4]", "A_a", 4, 4, "M_theta**-1*D_theta"),
    # (3.37) S_ia = [I 0]
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[1,1]", "S_ia", 1, 1, "1", note="printed as [I 0]"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[1,2]", "S_ia", 1, 2, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[1,3]", "S_ia", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[1,4]", "S_ia", 1, 4, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[2,1]", "S_ia", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[2,2]", "S_ia", 2, 2, "1"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[2,3]", "S_ia", 2, 3, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.37", "S_ia[2,4]", "S_ia", 2, 4, "0"),
    # (3.40)-(3.43) S_ai = [I; S]
    PrintedEntry(
        _RIGID_1DOF_PD,
        "3.40",
        "S_ai[1,1]",
        "S_ai",
        1,
        1,
        "1",
        note=(
            "S_ai = [I; S] (4x2): rows 1-2 are the printed I, rows 3-4 are S = [[S_11, S_12], "
            "[0, 0]] from (3.41)"
        ),
    ),
    PrintedEntry(_RIGID_1DOF_PD, "3.40", "S_ai[1,2]", "S_ai", 1, 2, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.40", "S_ai[2,1]", "S_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.40", "S_ai[2,2]", "S_ai", 2, 2, "1"),
    PrintedEntry(
        _RIGID_1DOF_PD,
        "3.42",
        "S_11",
        "S_ai",
        3,
        1,
        "1 - K_p**-1*k_e*(M*M_d**-1 - 1) - K_p**-1*K_theta*M*M_theta**-1",
    ),
    PrintedEntry(
        _RIGID_1DOF_PD, "3.43", "S_12", "S_ai", 3, 2, "K_p**-1*K_d - K_p**-1*D_theta*M*M_theta**-1"
    ),
    PrintedEntry(_RIGID_1DOF_PD, "3.41", "S_ai[4,1]", "S_ai", 4, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.41", "S_ai[4,2]", "S_ai", 4, 2, "0"),
    # (3.44) B_ai
    PrintedEntry(_RIGID_1DOF_PD, "3.44", "B_ai[1,1]", "B_ai", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.44", "B_ai[2,1]", "B_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.44", "B_ai[3,1]", "B_ai", 3, 1, "-K_p**-1*K_d"),
    PrintedEntry(_RIGID_1DOF_PD, "3.44", "B_ai[4,1]", "B_ai", 4, 1, "1"),
    # (3.51) A_des
    PrintedEntry(_RIGID_1DOF_PD, "3.51", "A_des[1,1]", "A_des", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_PD, "3.51", "A_des[1,2]", "A_des", 1, 2, "1"),
    PrintedEntry(
        _RIGID_1DOF_PD, "3.51", "A_des[2,1]", "A_des", 2, 1, "-M_theta**-1*(K_theta + k_e)"
    ),
    PrintedEntry(_RIGID_1DOF_PD, "3.51", "A_des[2,2]", "A_des", 2, 2, "-M_theta**-1*D_theta"),
    # ===== rigid-1dof-measured =====
    # (3.63) A_i
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.63", "A_i[1,1]", "A_i", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.63", "A_i[1,2]", "A_i", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.63", "A_i[2,1]", "A_i", 2, 1, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.63", "A_i[2,2]", "A_i", 2, 2, "-M_theta**-1*K_theta"),
    # (3.64) B_i
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.64", "B_i[1,1]", "B_i", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.64", "B_i[2,1]", "B_i", 2, 1, "M_theta**-1"),
    # (3.67) A_a
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[1,1]", "A_a", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[1,2]", "A_a", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[1,3]", "A_a", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[1,4]", "A_a", 1, 4, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[2,1]", "A_a", 2, 1, "-M**-1*K_p"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[2,2]", "A_a", 2, 2, "-M**-1*K_d"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[2,3]", "A_a", 2, 3, "M**-1*K_p"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[2,4]", "A_a", 2, 4, "M**-1*K_d"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[3,1]", "A_a", 3, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[3,2]", "A_a", 3, 2, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[3,3]", "A_a", 3, 3, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[3,4]", "A_a", 3, 4, "1"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[4,1]", "A_a", 4, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[4,2]", "A_a", 4, 2, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[4,3]", "A_a", 4, 3, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.67", "A_a[4,4]", "A_a", 4, 4, "M_theta**-1*D_theta"),
    # (3.68) B_a
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.68", "B_a[1,1]", "B_a", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.68", "B_a[2,1]", "B_a", 2, 1, "M**-1"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.68", "B_a[3,1]", "B_a", 3, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.68", "B_a[4,1]", "B_a", 4, 1, "M_theta**-1"),
    # (3.73) S_ia = [I 0]
    PrintedEntry(
        _RIGID_1DOF_MEASURED, "3.73", "S_ia[1,1]", "S_ia", 1, 1, "1", note="printed as [I 0]"
    ),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[1,2]", "S_ia", 1, 2, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[1,3]", "S_ia", 1, 3, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[1,4]", "S_ia", 1, 4, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[2,1]", "S_ia", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[2,2]", "S_ia", 2, 2, "1"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[2,3]", "S_ia", 2, 3, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.73", "S_ia[2,4]", "S_ia", 2, 4, "0"),
    # (3.75)-(3.78) S_ai = [I; S] (printed label S_ia)
    PrintedEntry(
        _RIGID_1DOF_MEASURED,
        "3.75",
        "S_ai[1,1]",
        "S_ai",
        1,
        1,
        "1",
        note=(
            "label says S_ia in (3.75) (S_ia = [I; S]) but the matrix is S_ai; rows 1-2 are "
            "the printed I, rows 3-4 are S = [[S_11, S_12], [0, 0]] from (3.76)"
        ),
    ),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.75", "S_ai[1,2]", "S_ai", 1, 2, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.75", "S_ai[2,1]", "S_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.75", "S_ai[2,2]", "S_ai", 2, 2, "1"),
    PrintedEntry(
        _RIGID_1DOF_MEASURED, "3.77", "S_11", "S_ai", 3, 1, "1 - K_p**-1*K_theta*M*M_theta"
    ),
    PrintedEntry(
        _RIGID_1DOF_MEASURED,
        "3.78",
        "S_12",
        "S_ai",
        3,
        2,
        "K_p**-1*K_d - K_p**-1*D_theta*M*M_theta",
    ),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.76", "S_ai[4,1]", "S_ai", 4, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.76", "S_ai[4,2]", "S_ai", 4, 2, "0"),
    # (3.79) B_ai
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.79", "B_ai[1,1]", "B_ai", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.79", "B_ai[2,1]", "B_ai", 2, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.79", "B_ai[3,1]", "B_ai", 3, 1, "-K_p**-1*K_d"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.79", "B_ai[4,1]", "B_ai", 4, 1, "1"),
    # (3.80) K_ai
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.80", "K_ai[1,1]", "K_ai", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.80", "K_ai[2,1]", "K_ai", 2, 1, "0"),
    PrintedEntry(
        _RIGID_1DOF_MEASURED, "3.80", "K_ai[3,1]", "K_ai", 3, 1, "K_p**-1*(M*M_theta**-1 - 1)"
    ),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.80", "K_ai[4,1]", "K_ai", 4, 1, "0"),
    # (3.83) A_des
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.83", "A_des[1,1]", "A_des", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.83", "A_des[1,2]", "A_des", 1, 2, "1"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.83", "A_des[2,1]", "A_des", 2, 1, "-M_theta**-1*K_theta"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.83", "A_des[2,2]", "A_des", 2, 2, "-M_theta**-1*D_theta"),
    # (3.84) B_des
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.84", "B_des[1,1]", "B_des", 1, 1, "0"),
    PrintedEntry(_RIGID_1DOF_MEASURED, "3.84", "B_des[2,1]", "B_des", 2, 1, "M_theta**-1"),
]
