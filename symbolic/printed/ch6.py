"""Chapter 6 (experiments on the KUKA-DLR lightweight arm, model ``lwr-joint``).

The thesis prints the joint model and controller equations (6.1)-(6.14) and the switching
laws (6.15)-(6.21) there, but no closed-loop matrices (no A_i, A_a, S_ai, S_ia, B_ai, K_ai,
A_des or B_des), so there is nothing to transcribe and nothing is invented.
"""

from symbolic.printed.entry import PrintedEntry

CH6: list[PrintedEntry] = []
