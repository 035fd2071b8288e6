#!/usr/bin/python3
"""Contact coefficients for the LAMMPS comparison inputs (in.bench), derived from physics.md §2.

Stdlib only. Prints physics.md §2 Table I, the `pair_style gran/hertz/history` numbers used by
in.bench, and the restitution each form gives at several impact speeds, so that every number
in in.bench's comments can be reproduced:

    /usr/bin/python3 coefficients.py [--vref 0.01]

Why gran/hertz/history needs a fitted damping coefficient:
  granlift (LIGGGHTS `hertz`):     Fn = k*n d^(3/2) + g*n d^(1/4) vn
  LAMMPS gran/hertz/history:   Fn = sqrt(d R*) (Kn d + m* gn vn) = Kn sqrt(R*) d^(3/2)
                                                                  + m* gn sqrt(R*) d^(1/2) vn
The elastic parts agree exactly with Kn = k*n / sqrt(R*) = (4/3) E*. The damping terms have
different powers of the overlap d, so no constant gn reproduces g*n d^(1/4) at every overlap.
With d^(1/4) the head-on restitution is independent of the impact speed; with d^(1/2) it is not.
Non-dimensionalise m* d'' = -k d^(3/2) - c d^p d' with d0 = (m* v^2/k)^(2/5), T = d0/v:
    x'' = -x^(3/2) - a x^p x'
  p = 1/4 (granlift):    a = g*n / sqrt(m* k*n) = sqrt(5)|beta|, the same for every speed
  p = 1/2 (LAMMPS):  a = gn sqrt(R*) d0^(3/2) / v, which grows like v^(1/5)
So gn is chosen such that e = 0.6 exactly at one reference impact speed v_ref, the same a for the
grain-grain and the grain-wall contacts (the ODE is the same; only m*, R* differ).
"""

import argparse
import math

# physics.md §2 material (SI).
D = 1.5e-3  # grain diameter, m
RHO = 2500.0  # grain density, kg/m^3
E_MOD = 5e6  # Young's modulus, Pa
NU = 0.45  # Poisson's ratio
E_REST = 0.6  # restitution coefficient
MU = 0.5  # sliding friction


def restitution(alpha, p, dx=5e-4):
    """Head-on rebound speed / approach speed for x'' = -x^1.5 - alpha x^p x', x(0)=0, x'(0)=1.

    RK4 in the dimensionless time; no clamp on the force (the contact ends when x returns to 0).
    """

    def acc(x, v):
        xp = x if x > 0.0 else 0.0
        return -(xp**1.5) - alpha * (xp**p) * v

    x, v, h = 0.0, 1.0, dx
    for _ in range(int(50.0 / dx)):  # an elastic contact lasts ~3.2; longer: overdamped
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
        k3x, k3v = v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
        xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
        vn = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if xn <= 0.0 and vn < 0.0:
            # linear interpolation of the exit velocity at x = 0
            f = x / (x - xn)
            return -(v + f * (vn - v))
        x, v = xn, vn
    return 0.0


def solve_alpha(e_target, p):
    lo, hi = 0.0, 2.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if restitution(mid, p) > e_target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vref", type=float, default=0.01,
                    help="impact speed (m/s) at which gran/hertz/history matches e (default 0.01)")
    args = ap.parse_args()
    vref = args.vref

    r = D / 2
    m = RHO * math.pi * D**3 / 6
    beta = math.log(E_REST) / math.sqrt(math.log(E_REST) ** 2 + math.pi**2)
    e_star = E_MOD / (2 * (1 - NU**2))
    ratio_t = 3 * (1 - NU) / (2 - NU)

    print(f"m = rho pi d^3/6 = {m:.6e} kg, beta = {beta:.6f}, E* = E/(2(1-nu^2)) = {e_star:.6e} Pa")
    print(f"3(1-nu)/(2-nu) = {ratio_t:.6f}")

    # column: (name, effective mass, effective radius, granlift factor for g*n, for g*t)
    cols = [("grain-grain", m / 2, D / 4, math.sqrt(5 / 2), math.sqrt(5 / 3)),
            ("grain-wall", m, r, math.sqrt(5), math.sqrt(10 / 3))]

    print("\nphysics.md §2 Table I")
    table = {}
    for name, _, reff, fn, ft in cols:
        kn = (4 / 3) * e_star * math.sqrt(reff)
        kt = ratio_t * kn
        gn = -fn * beta * math.sqrt(m * kn)
        gt = -ft * beta * math.sqrt(m * kt)
        table[name] = (kn, kt, gn, gt)
        print(f"  {name:12s} k*n={kn:.5e} k*t={kt:.5e} g*n={gn:.5f} g*t={gt:.5f}")

    a_spec = solve_alpha(E_REST, 0.25)
    a_lmp = solve_alpha(E_REST, 0.5)
    print(f"\nsqrt(5)|beta| = {math.sqrt(5) * -beta:.6f}; e({math.sqrt(5) * -beta:.6f}, p=1/4) = "
          f"{restitution(math.sqrt(5) * -beta, 0.25):.5f}  (granlift form, any speed)")
    print(f"alpha for e = {E_REST} with p = 1/4: {a_spec:.6f}")
    print(f"alpha for e = {E_REST} with p = 1/2 (LAMMPS gran/hertz/history): {a_lmp:.6f}")

    Kn = (4 / 3) * e_star
    Kt = ratio_t * Kn
    xt = math.sqrt((2 / 3) * ratio_t)  # g*t/g*n in both columns of Table I
    print(f"\ngran/hertz/history: Kn = (4/3)E* = {Kn:.6e} Pa, Kt = {ratio_t:.6f} Kn = {Kt:.6e} Pa")
    print(f"g*t/g*n = sqrt(2(1-nu)/(2-nu)) = {xt:.6f}")
    print(f"v_ref = {vref} m/s")
    for name, meff, reff, _, _ in cols:
        k = Kn * math.sqrt(reff)
        d0 = (meff * vref**2 / k) ** 0.4
        gn = a_lmp * vref / (math.sqrt(reff) * d0**1.5)
        gt = xt * gn
        # overlap at which the LAMMPS damping coefficient equals granlift's g*n d^(1/4)
        dref = (table[name][2] / (meff * gn * math.sqrt(reff))) ** 4
        print(f"  {name:12s} d0={d0:.4e} m  gamma_n={gn:.6e} gamma_t={gt:.6e} 1/(s m)"
              f"  (= granlift damping at overlap {dref:.3e} m = {dref / D:.2e} d)")
        for v in (0.001, 0.01, 0.1, 1.0):
            d0v = (meff * v**2 / k) ** 0.4
            a = gn * math.sqrt(reff) * d0v**1.5 / v
            print(f"      impact {v:6.3f} m/s: e = {restitution(a, 0.5):.4f}")


if __name__ == "__main__":
    main()
