"""Print the fluid validation table (markdown) of docs/validation.md from
fresh runs of the analytic cases: /usr/bin/python3 scripts/validation_table.py"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "plugin"))

from rockscour.validation import lbm_cases as C  # noqa: E402

REFERENCE = {
    "couette": "series solution, impulsively started Couette flow",
    "poiseuille": "series solution, gravity-driven Poiseuille start-up",
    "inclined_film": "series solution, film on a 30° plane, free-slip surface",
    "taylor_green": "Stokes decay exp(-3νk²t), 3-D Taylor-Green, Re=U/(νk)=1e-3",
}
RESOLUTIONS = {"taylor_green": (16, 24, 32, 48)}

print("| case | reference | model | cells across | relative L2 error | observed order |")
print("|---|---|---|---|---|---|")
for case, run in C.CASES.items():
    for collision in ("mrt", "bgk"):
        results = [run(n, collision) for n in RESOLUTIONS.get(case, (8, 16, 32, 64))]
        order = C.observed_order(results)
        errors = ", ".join(f"{r['error']:.2e}" for r in results)
        cells = ", ".join(str(r["n"]) for r in results)
        print(f"| {case} | {REFERENCE[case]} | {collision.upper()} | {cells} | {errors} | {order:.2f} |")
