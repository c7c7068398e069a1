"""Fit the S1 spring's constants (2.3)-(2.4) and print them with the fit's residual.

Run from the repository: ``python tools/fit_s1_spring.py``.
"""

from armlab.models.spring_fit import fit_s1_spring, unconstrained_offset_spring

if __name__ == "__main__":
    params, info = fit_s1_spring()
    print(f"k_eq={params.k_eq:.10e}, x0={params.x0}, a={params.a}, b={params.b}")
    print(info)
    for sign in (-1, 1):
        print(f"psi_sign={sign:+d}: unconstrained k_eq, x0, rms =",
              unconstrained_offset_spring(sign))
