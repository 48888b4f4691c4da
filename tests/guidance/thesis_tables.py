"""The thesis's design tables as the tests' expectations, typed here from the thesis, kept
apart from the modules under test (``guidance/design``) so that a test never compares a
module with its own copy of the numbers.

Tables 4.1 and 4.2 are printed as tables in the thesis text (section 4.2.2). Table 6.2
(section 6.3.1.1) and Table 7.1 (section 7.3.1) are figures-with-tables in the thesis; the
values here are their printed entries; the path lengths of Table 7.1 also appear in the prose
of section 7.3.1 (445, 608, 789 m at z0 = −200 m; 240, 313, 399 m at −100 m — the prose's
399 m against the table's 398 m is within the print rounding; 338–594 m at +200 m; 181–300 m
at +100 m).
"""

#: Table 4.1: λ1 → half-width of the region of applicability, km (printed to 3 decimals).
TABLE_4_1 = {0.0002: 7.854, 0.0004: 3.927, 0.0007: 2.243, 0.001: 1.571}

#: Table 4.2: φ_req in deg; rows χe = π/12, π/6, π/4, π/3, 5π/12, π/2; columns λ1 = 0.001,
#: 0.002, 0.003, 0.004 (V = 50 m/s, g = 9.8065 m/s²).
TABLE_4_2_LAMBDAS = (0.001, 0.002, 0.003, 0.004)
TABLE_4_2 = (
    (-3.7750, -7.5175, -11.1966, -14.7847),
    (-7.2641, -14.3019, -20.9268, -27.0155),
    (-10.2187, -19.8257, -28.4043, -35.7938),
    (-12.4500, -23.8242, -33.5179, -41.4482),
    (-13.8336, -26.2199, -36.4547, -44.5666),
    (-14.3019, -27.0155, -37.4087, -45.5597),
)

#: Table 6.2: y0 (m) → path length range (m), best (c1, c2).
TABLE_6_2 = {
    200.0: dict(length_range_m=(470.0, 2300.0), best=(0.53, 0.0350)),
    500.0: dict(length_range_m=(800.0, 2800.0), best=(0.70, 0.0200)),
    1000.0: dict(length_range_m=(1390.0, 3700.0), best=(0.90, 0.0125)),
    2500.0: dict(length_range_m=(2900.0, 5900.0), best=(0.97, 0.0110)),
}

#: Table 7.1: (z0 m, γp deg, best (c3, c4), best length m, length with (0.17, 0.69) m).
TABLE_7_1 = (
    (-200.0, 10.0, (0.34, 0.17), 445.0, 789.0),
    (-200.0, 0.0, (0.22, 0.39), 608.0, 789.0),
    (-200.0, -5.0, (0.17, 0.69), 789.0, 789.0),
    (-100.0, 10.0, (0.35, 0.16), 240.0, 398.0),
    (-100.0, 0.0, (0.23, 0.37), 313.0, 398.0),
    (-100.0, -5.0, (0.17, 0.69), 398.0, 398.0),
    (200.0, 10.0, (0.22, 0.75), 594.0, 789.0),
    (200.0, 0.0, (0.37, 0.34), 418.0, 789.0),
    (200.0, -10.0, (0.45, 0.19), 338.0, 789.0),
    (100.0, 10.0, (0.22, 0.75), 300.0, 398.0),
    (100.0, 0.0, (0.34, 0.32), 216.0, 398.0),
    (100.0, -10.0, (0.46, 0.18), 181.0, 398.0),
)
