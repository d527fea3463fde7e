"""The paper's published numbers (Fu, Guan, Chen 2026; SPEC §5), kept with table numbers."""

TABLE1 = {  # 80 km/h baseline, total contact force [N]
    "line_test": {"min": 69.64, "max": 165.83, "mean": 104.03, "std": 21.03},
    "paper": {"min": 82.43, "max": 142.53, "mean": 116.06, "std": 17.27},
}
TABLE2 = {  # 120 km/h, total contact force [N]
    "baseline": {"max": 190.40, "min": 33.42, "mean": 110.69, "std": 40.57},
    "adverse": {"max": 263.92, "min": 0.00, "mean": 112.44, "std": 50.98},
}
TABLE3 = [  # elements per span, max step [ms], eta_phi [deg], F_std [N], eta_U [%]
    {"elements_per_span": 4, "max_step_ms": 0.2, "eta_phi": 1.018995, "eta_sigma": 50.9804, "eta_U": 18.5873},
    {"elements_per_span": 8, "max_step_ms": 0.2, "eta_phi": 1.018295, "eta_sigma": 50.9145, "eta_U": 18.3763},
    {"elements_per_span": 8, "max_step_ms": 0.1, "eta_phi": 1.018295, "eta_sigma": 50.9145, "eta_U": 18.3763},
]
TABLE4 = {  # optimised change ratios r
    "baseline": {"l0": 0.150, "lk": 0.1506, "kb": 3500.0, "cb": 80.0},
    "r": {"l0": 0.0, "lk": -0.30, "kb": -0.30, "cb": 0.05},
}
TABLE5 = {
    "before": {"eta_phi": 1.02, "eta_sigma": 50.98, "eta_U": 18.59},
    "after": {"eta_phi": 0.63, "eta_sigma": 39.21, "eta_U": 10.33},
    "improvement_pct": {"eta_phi": 38.24, "eta_sigma": 23.09, "eta_U": 44.43},
    "pearson_before": -0.713, "xcorr_before": 0.759, "xcorr_lag_before": 0.015,
    "pearson_after": -0.337, "xcorr_after": 0.402, "xcorr_lag_after": 0.022,
}
TABLE6 = {
    "seeds": [2026, 2117, 2208, 2299, 2390],
    "baseline_mean_sd": {"eta_phi": (0.968, 0.031), "eta_sigma": (51.103, 0.103), "eta_U": (18.444, 0.114)},
    "optimised_mean_sd": {"eta_phi": (0.604, 0.019), "eta_sigma": (39.249, 0.030), "eta_U": (10.288, 0.049)},
    "improvement_range_pct": {"eta_phi": (37.25, 37.81), "eta_sigma": (23.09, 23.30), "eta_U": (44.01, 44.40)},
}
TABLE7 = {
    "W1": {"w": (0.40, 0.35, 0.25), "J_opt": 0.657, "reduction_pct": 34.30},
    "W2": {"w": (0.50, 0.30, 0.20), "J_opt": 0.653, "reduction_pct": 34.71},
    "W3": {"w": (0.30, 0.35, 0.35), "J_opt": 0.650, "reduction_pct": 34.96},
}
TABLE8 = {
    "ordinary_120": {"eta_phi": (0.463, 0.283, -38.79), "eta_sigma": (40.573, 21.833, -46.19),
                     "eta_U": (8.929, 4.665, -47.75)},
    "adverse_100": {"eta_phi": (0.925, 0.649, -29.91), "eta_sigma": (46.942, 41.489, -11.62),
                    "eta_U": (18.080, 10.460, -42.14)},
}
SENSITIVITY_RANKING = {  # §4.3 / Fig 18: first-ranked parameter per index (+10 % OAT)
    "eta_phi": "lk", "eta_sigma": "kb", "eta_U": "kb",
}
TABLE3_CHANGES_PCT = {  # §3.3: 4 el./span, 0.2 ms vs 8 el./span, 0.1 ms (baseline of Table 3)
    "eta_phi": 0.07, "eta_sigma": 0.13, "eta_U": 1.15,
}
F0_CHECK_MAX_ABS_PCT = {  # §4.1: largest |change| over F0 ±30 %
    "eta_phi": 0.40, "eta_sigma": 0.04, "eta_U": 0.31,
}
TABLE6_MEAN_IMPROVEMENT_PCT = {  # §4.3 text beside Table 6
    "eta_phi": 37.59, "eta_sigma": 23.20, "eta_U": 44.22,
}
SENSITIVITY_SIGNS = {  # §4.1 / Figs 8–10 text: sign of the effect of a positive perturbation
    ("l0", "eta_phi"): -1, ("l0", "eta_U"): +1,
    ("lk", "eta_phi"): +1, ("lk", "eta_U"): +1,                         # "a moderate reduction in lk ..."
    ("kb", "eta_phi"): +1, ("kb", "eta_sigma"): +1, ("kb", "eta_U"): +1,  # "increasing kb ... all three"
    ("cb", "eta_sigma"): -1, ("cb", "eta_U"): -1,
}
SENSITIVITY_SIGNS_MORE = {  # issue 18 item 3: §4.1 signs not among the first 28 statements
    ("cb", "eta_phi"): -1,   # L154: "Parameter cb generally suppresses the maximum pitch angle"
}
VALIDATION_TOLERANCE_PCT = 20.0   # L113: Table 1 "relative deviations below 20%" of the line test
CONVERGENCE_MAX_CHANGE_PCT = 1.2  # L132, SPEC §5: Table 3 index changes ≤ 1.2 % (largest 1.15 %)
F0_IMMATERIAL_PCT = 1.0           # L152 "does not materially alter": our reading, < 1 % (paper: ≤ 0.40 %)
