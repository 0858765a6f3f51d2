"""Independent reference for the sticking speed of two equal grains: the
head-on two-grain ODE of Eqs. 1 and 25 (with its max(0, ...) clamp) integrated
by scipy's DOP853 at rtol 1e-11, and bisected on the impact speed.

    m_red d²δ/dt² = F_adh − max(0, (2/3) E/(1−ν²) √r_red (δ^{3/2} + A δ' √δ)),
    F_adh = 4 π γ r_red,   δ(0) = 0,   δ'(0) = v.

The pair escapes when δ returns to 0 moving apart; it is stuck once its energy
½ m_red δ'² − F_adh δ + (2/5) k δ^{5/2} is negative (the clamped damping
only ever removes energy). No time step: this is the dt → 0 limit that the
DEM's sticking speed must approach.

Usage: python3 sticking_speed.py [out.json]   (writes tests/reference/sticking_speed.json)
"""
import json
import math
import sys

from scipy.integrate import solve_ivp

# Table 1 material, as in pipeline.toml
E, NU, GAMMA, RHO = 54e9, 0.17, 0.014, 3000.0


def sticks(v, diameter, A):
    r = diameter / 2
    m = RHO * 4 / 3 * math.pi * r**3
    m_red, r_red = m / 2, r / 2
    k = 2 / 3 * E / (1 - NU**2) * math.sqrt(r_red)
    f_adh = 4 * math.pi * GAMMA * r_red
    # time scale: the Hertz contact time at this speed (or at the adhesion's)
    d_max = max((15 * m_red * v * v / (16 * (E / (2 * (1 - NU**2))) * math.sqrt(r_red))) ** 0.4, (f_adh / k) ** (2 / 3))

    def rhs(t, y):
        d, dd = y
        if d <= 0:
            return [dd, 0.0]
        sd = math.sqrt(d)
        return [dd, (f_adh - max(0.0, k * (d * sd + A * dd * sd))) / m_red]

    def escaped(t, y):
        return y[0]

    escaped.terminal, escaped.direction = True, -1

    def bound(t, y):
        d, dd = max(y[0], 0.0), y[1]
        return 0.5 * m_red * dd * dd - f_adh * d + 0.4 * k * d**2.5

    bound.terminal, bound.direction = True, -1
    t_scale = d_max / v
    sol = solve_ivp(rhs, (0.0, 200 * t_scale), [0.0, v], method="DOP853",
                    rtol=1e-11, atol=[1e-13 * d_max, 1e-13 * v], events=[escaped, bound],
                    max_step=t_scale / 200)
    if sol.t_events[0].size:
        return False
    if sol.t_events[1].size:
        return True
    raise RuntimeError(f"undecided at v = {v}")


def sticking_speed(diameter, A, rel_tol=1e-7):
    lo, hi = 0.0, 1e-3
    while sticks(hi, diameter, A):
        lo, hi = hi, 2 * hi
    if lo == 0.0:
        v = hi
        while not sticks(v, diameter, A):
            hi, v = v, v / 2
        lo = v
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if sticks(mid, diameter, A):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


CASES = [(50e-6, 3.26e-7), (50e-6, 3e-7)]


def reference():
    return {
        "what": "sticking speed of two equal grains of the Table 1 material, head-on, the ODE of Eqs. 1 and 25 "
                "with its clamp, scipy DOP853 rtol 1e-11, bisected to 1e-7 (tests/reference/sticking_speed.py)",
        "cases": [{"diameter_m": d, "dissipation_s": a, "sticking_speed_m_s": sticking_speed(d, a)} for d, a in CASES],
    }


if __name__ == "__main__":
    # with a path: write the committed reference; without: print it
    text = json.dumps(reference(), indent=1)
    if len(sys.argv) > 1:
        open(sys.argv[1], "w").write(text + "\n")
    else:
        print(text)
