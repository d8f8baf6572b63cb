"""ISO/TS 15066 body regions: the effective spring constants and force limits of the body
model (Annex A), against which the FTS evaluator judges a contact's peak force."""

ISO_BODY_REGIONS = {
    "hand": {"stiffness": 75e3, "quasi_static": 140.0, "transient": 280.0},
    "lower_arm": {"stiffness": 40e3, "quasi_static": 160.0, "transient": 320.0},
    "upper_arm": {"stiffness": 30e3, "quasi_static": 150.0, "transient": 300.0},
}
"""Per region: effective spring constant (N/m) and the quasi-static and transient force
limits (N) (Table A.2: transient = 2 x quasi-static)."""
