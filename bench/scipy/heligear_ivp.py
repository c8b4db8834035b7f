"""The heligear equations (docs/model/02-equations.md) integrated with scipy's solve_ivp.

Reads the resolved parameters of one case from `heligear params CONFIG --json`
(so both sides integrate exactly the same model), integrates the transient and
the record of the config's solver settings with an adaptive solver, and prints
the torsional RMS (g) over the record, sampled at the heligear step grid, and
the wall time.

Usage: python heligear_ivp.py params.json METHOD RTOL
"""

import json
import math
import sys
import time

from scipy.integrate import solve_ivp

G = 9.80665


def build(params):
    p = params["resolved"]
    s = params["solver"]
    pin, gear = p["pinion"], p["gear"]
    cb, sb = math.cos(p["base_helix_angle"]), math.sin(p["base_helix_angle"])
    mp, mg = pin["mass"], gear["mass"]
    me = 1.0 / (pin["base_radius"] ** 2 / pin["polar_inertia"] + gear["base_radius"] ** 2 / gear["polar_inertia"])
    fm = p["pinion_torque"] / pin["base_radius"]
    omega = 2.0 * math.pi * pin["teeth"] * p["pinion_speed_rpm"] / 60.0
    km = p["mesh_stiffness"]["mean"]
    ac, asn = p["mesh_stiffness"]["cos"], p["mesh_stiffness"]["sin"]
    harmonics = list(zip(range(1, len(ac) + 1), ac, asn))
    cm, b = p["mesh_damping"], p["half_backlash"]
    e0, er, phi = p["pitch_error"]["mean"], p["pitch_error"]["amplitude"], p["pitch_error"]["phase"]
    kpy, cpy = pin["transverse"]["stiffness"], pin["transverse"]["damping"]
    kgy, cgy = gear["transverse"]["stiffness"], gear["transverse"]["damping"]
    kpz, cpz = pin["axial"]["stiffness"], pin["axial"]["damping"]
    kgz, cgz = gear["axial"]["stiffness"], gear["axial"]["damping"]

    def rhs(t, y):
        ph = omega * t
        k = km
        for n, a, c in harmonics:
            k += a * math.cos(n * ph) + c * math.sin(n * ph)
        arg = ph + phi
        e = e0 + er * math.sin(arg)
        ed = er * omega * math.cos(arg)
        yp, yg, zp, zg, x, vyp, vyg, vzp, vzg, vx = y
        d = (x - yp + yg - e) * cb + (zp - zg) * sb
        dd = (vx - vyp + vyg - ed) * cb + (vzp - vzg) * sb
        f = k * (d - min(max(d, -b), b)) + cm * dd
        fy, fz = f * cb, f * sb
        return [
            vyp, vyg, vzp, vzg, vx,
            (fy - cpy * vyp - kpy * yp) / mp,
            (-fy - cgy * vyg - kgy * yg) / mg,
            (-fz - cpz * vzp - kpz * zp) / mp,
            (fz - cgz * vzg - kgz * zg) / mg,
            (fm - fy) / me,
        ]

    # Static equilibrium, as GearPairModel::static_equilibrium.
    fz = fm * sb / cb
    yp, yg, zp, zg = fm / kpy, -fm / kgy, -fz / kpz, fz / kgz
    delta = b + fm / cb / km
    x = (delta - (zp - zg) * sb) / cb + yp - yg + e0 + er * math.sin(phi)
    y0 = [yp, yg, zp, zg, x, 0.0, 0.0, 0.0, 0.0, 0.0]

    def error_acc(t):
        return -er * omega * omega * math.sin(omega * t + phi)

    period = 2.0 * math.pi / omega
    return rhs, y0, error_acc, period, s


def main():
    params = json.load(open(sys.argv[1]))
    method, rtol = sys.argv[2], float(sys.argv[3])
    rhs, y0, error_acc, period, s = build(params)
    spp, transient, recorded = s["steps_per_mesh_period"], s["transient_mesh_periods"], s["recorded_mesh_periods"]
    scale = [5e-5] * 5 + [5e-3] * 5  # typical displacement (m) and velocity (m/s)
    atol = [rtol * v for v in scale]
    t_rec = transient * period
    t_end = (transient + recorded) * period
    n = spp * recorded
    t_eval = [t_rec + i * period / spp for i in range(n)]
    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_end), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
    a = [rhs(t, sol.y[:, i])[9] - error_acc(t) for i, t in enumerate(sol.t)]
    wall = time.perf_counter() - start
    mean = sum(a) / len(a)
    rms = math.sqrt(sum((v - mean) ** 2 for v in a) / len(a)) / G
    print(json.dumps({
        "method": method, "rtol": rtol, "torsional_rms_g": rms, "wall_s": wall,
        "mesh_periods": transient + recorded, "rhs_evaluations": int(sol.nfev), "status": int(sol.status),
    }))


if __name__ == "__main__":
    main()
