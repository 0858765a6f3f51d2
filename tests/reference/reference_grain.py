"""Independent high-accuracy integration of one separated grain (Sect. 5.1).

The same equations as dustball's ablation stage -- drag (Eq. 32) with gravity
on a spherical Earth, heating with radiation to the environment (Eq. 34, T_env
of Eq. 12) and Knudsen-Langmuir / Clausius-Clapeyron mass loss (Eq. 35) --
written from the paper with scipy's Radau at rtol 1e-10, and an atmosphere
from pymsis (NRLMSISE-00, version 0) on a 10 m grid with a cubic spline in
ln rho. Nothing of dustball is used. Writes reference_grain.json: heights of
1 % mass loss, of peak luminosity and of 99 % mass loss of a 60 um grain
released at 120 km for three heats of ablation.

Run:  python3 tests/reference/reference_grain.py [output.json]
"""
import json
import sys

import numpy as np
import pymsis
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

# Table 1 and Sect. 4 of the paper; the atmosphere of pipeline.toml
RHO_G, CP, EPS, TB, PSI, MU_U = 3000.0, 1000.0, 1.0, 2100.0, 0.5, 23.0
GAMMA, LAMBDA, TAU = 1.0, 1.0, 0.01
E0 = 1362.0
SIGMA, KB, AMU, PA = 5.670374419e-8, 1.380649e-23, 1.66053906660e-27, 101325.0
RE, G0 = 6.371e6, 9.80665
H0, V0, COSZ, HB = 200e3, 23730.0, 0.55, 120e3
RADIUS = 30e-6
DATE, LAT, LON, F107, F107A, AP = "2005-10-08T16:05", 49.91, 14.78, 78.8, 94.2, 26.0
T_ENV = (E0 / (4 * EPS * SIGMA)) ** 0.25

heights = np.arange(60e3, 130e3 + 1, 10.0)
out = pymsis.calculate(np.datetime64(DATE), LON, LAT, heights / 1e3, F107, F107A, [[AP] * 7], version=0)
ln_rho = CubicSpline(heights, np.log(np.asarray(out[..., 0], dtype=float).ravel()))


def height(x, z):
    return np.hypot(x, z + RE) - RE


def rhs(t, y, L):
    x, z, vx, vz, r, T = y
    mu = MU_U * AMU
    h = height(x, z)
    rho = np.exp(ln_rho(h))
    v = np.hypot(vx, vz)
    d = np.hypot(x, z + RE)
    g = G0 * RE * RE / d ** 2
    m = 4 / 3 * np.pi * RHO_G * r ** 3
    S, A = np.pi * r * r, 4 * np.pi * r * r
    drag = GAMMA * S * rho * v * v / m
    # Eq. 35
    dmdt = -A * PSI * PA * np.exp(L * mu / (KB * TB)) * np.exp(-L * mu / (KB * T)) * np.sqrt(mu / (2 * np.pi * KB * T))
    # Eq. 34
    dTdt = (LAMBDA * S * rho * v ** 3 / 2 + SIGMA * EPS * A * (T_ENV ** 4 - T ** 4) + L * dmdt) / (CP * m)
    drdt = dmdt / (4 * np.pi * RHO_G * r * r)
    return [vx, vz, -drag * vx / v - g * x / d, -drag * vz / v - g * (z + RE) / d, drdt, dTdt]


def start():
    # straight line from (0, 0, H0) along (sin z, 0, -cos z) to the height HB
    a, b, c = RE + H0, RE + HB, COSZ
    s = a * c - np.sqrt(a * a * c * c - a * a + b * b)
    sinz = np.sqrt(1 - c * c)
    return [s * sinz, H0 - s * c, V0 * sinz, -V0 * c, RADIUS, T_ENV]


def run(L):
    y0 = start()
    m0 = 4 / 3 * np.pi * RHO_G * RADIUS ** 3
    r01 = RADIUS * 0.99 ** (1 / 3)
    r99 = RADIUS * 0.01 ** (1 / 3)
    def ev01(t, y, L):
        return y[4] - r01

    def ev99(t, y, L):
        return y[4] - r99

    ev99.terminal = True
    sol = solve_ivp(rhs, (0, 30), y0, method="Radau", rtol=1e-10, atol=[1e-6, 1e-6, 1e-8, 1e-8, 1e-16, 1e-8],
                    args=(L,), dense_output=True, events=[ev01, ev99])
    t01 = sol.t_events[0][0]
    # a grain slowed down by drag may stop ablating before it has lost 99 %
    t99 = sol.t_events[1][0] if len(sol.t_events[1]) else None
    tt = np.linspace(t01, t99 if t99 is not None else sol.t[-1], 40001)
    Y = sol.sol(tt)
    lum = []
    mu = MU_U * AMU
    for k in range(len(tt)):
        x, z, vx, vz, r, T = Y[:, k]
        v2 = vx * vx + vz * vz
        dmdt = -4 * np.pi * r * r * PSI * PA * np.exp(L * mu / (KB * TB) - L * mu / (KB * T)) * np.sqrt(mu / (2 * np.pi * KB * T))
        lum.append(-TAU * v2 / 2 * dmdt)
    lum = np.array(lum)
    k = int(np.argmax(lum))
    # refine the peak with a parabola through the three samples around it
    if 0 < k < len(tt) - 1:
        y1, y2, y3 = lum[k - 1], lum[k], lum[k + 1]
        dk = 0.5 * (y1 - y3) / (y1 - 2 * y2 + y3)
    else:
        dk = 0.0
    tpk = tt[k] + dk * (tt[1] - tt[0])
    h = lambda t: float(height(*sol.sol(t)[:2]))
    return {
        "heat_of_ablation_J_kg": L,
        "height_1pct_mass_loss_m": h(t01),
        "height_peak_luminosity_m": h(tpk),
        "height_99pct_mass_loss_m": h(t99) if t99 is not None else None,
        "final_mass_fraction": float((sol.y[4, -1] / RADIUS) ** 3),
        "peak_luminosity_W": float(lum[k]),
        "time_1pct_s": float(t01), "time_peak_s": float(tpk), "time_99pct_s": float(t99) if t99 is not None else None,
        "rhs_evaluations": int(sol.nfev),
    }


if __name__ == "__main__":
    path = sys.argv[1] if len(sys.argv) > 1 else "tests/reference/reference_grain.json"
    result = {
        "what": "one 60 um grain released at 120 km (instant break-up of pipeline.toml), scipy Radau rtol 1e-10",
        "radius_m": RADIUS,
        "cases": [run(L) for L in (3.5e6, 13.7e6, 25e6)],
    }
    with open(path, "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps(result, indent=1))
