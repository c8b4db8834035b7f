#!/usr/bin/env bash
# The same equations in C, against heligear, measured in one run.
#
#   bench/c/run.sh [CONFIG]      (default configs/baseline.toml, base case)
#
# One case at a time: bench/c/heligear.c, stiffness and pitch error
# tabulated on the RK4 grid as heligear does, at `gcc -O3` and at
# `gcc -O3 -march=native`; and with the Fourier series evaluated at every
# stage. Many cases at once: bench/c/heligear_lanes.c, structure of arrays,
# 1, 8, 16 and 32 lanes, at `-O3 -march=native` (IEEE arithmetic,
# heligear's operations) and with `-ffast-math` (reassociated and fused: a
# bound, not a peer). heligear's figures come from its throughput bench in the same run;
# the C programs and heligear alternate, REPS rounds (default 3), and each
# figure is the fastest of its rounds (the host is shared).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
target="${CARGO_TARGET_DIR:-$root/target}"
out="$root/target/bench-results/c"
mkdir -p "$out"
heligear="${HELIGEAR:-}"   # a heligear binary to use instead of building one
if [ -z "$heligear" ]; then
    cargo build --release --quiet -p heligear-cli
    heligear="$target/release/heligear"
fi
"$heligear" params "${1:-configs/baseline.toml}" --json > "$out/params.json"
python3 - "$out/params.json" > "$out/params.h" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
p, s = d["resolved"], d["solver"]
pin, gear, ms = p["pinion"], p["gear"], p["mesh_stiffness"]
v = {
    "MP": pin["mass"], "MG": gear["mass"], "IP": pin["polar_inertia"], "IG": gear["polar_inertia"],
    "RBP": pin["base_radius"], "RBG": gear["base_radius"], "ZP": pin["teeth"], "RPM": p["pinion_speed_rpm"],
    "KPY": pin["transverse"]["stiffness"], "CPY": pin["transverse"]["damping"],
    "KGY": gear["transverse"]["stiffness"], "CGY": gear["transverse"]["damping"],
    "KPZ": pin["axial"]["stiffness"], "CPZ": pin["axial"]["damping"],
    "KGZ": gear["axial"]["stiffness"], "CGZ": gear["axial"]["damping"],
    "BETA_B": p["base_helix_angle"], "KM": ms["mean"], "CM": p["mesh_damping"], "HB": p["half_backlash"],
    "TP": p["pinion_torque"], "E0": p["pitch_error"]["mean"], "ER": p["pitch_error"]["amplitude"],
    "PHI": p["pitch_error"]["phase"],
}
for k, x in v.items():
    print(f"#define {k} ({float(x)!r})")
print(f"#define NH {len(ms['cos'])}")
print("static const double AC[] = {" + ", ".join(repr(float(a)) for a in ms["cos"]) + "};")
print("static const double AS[] = {" + ", ".join(repr(float(a)) for a in ms["sin"]) + "};")
print(f"#define SPP {s['steps_per_mesh_period']}")
print(f"#define TRANSIENT {s['transient_mesh_periods']}")
print(f"#define RECORDED {s['recorded_mesh_periods']}")
PY
gcc -O3 -I "$out" -o "$out/one-O3" bench/c/heligear.c -lm
gcc -O3 -march=native -I "$out" -o "$out/one-native" bench/c/heligear.c -lm
# gcc keeps to 256-bit vectors on this kind of CPU unless told otherwise.
wide="-O3 -march=native -mprefer-vector-width=512"
gcc -O3 -march=native -DLANES=1 -I "$out" -o "$out/lanes1-native" bench/c/heligear_lanes.c -lm
for lanes in 8 16; do
    gcc $wide -DLANES=$lanes -I "$out" -o "$out/lanes$lanes-native" bench/c/heligear_lanes.c -lm
done
for lanes in 16 32; do
    gcc $wide -ffast-math -DLANES=$lanes -I "$out" -o "$out/lanes$lanes-fast" bench/c/heligear_lanes.c -lm
done
cargo bench -q -p heligear-core --bench throughput --no-run 2>/dev/null
bench=$(ls -t "$target"/release/deps/throughput-* | grep -v '\.d$' | head -n 1)
python3 - "$out" "$bench" "${REPS:-3}" <<'PY'
import json, re, subprocess, sys
out, bench, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
best = {}
def keep(name, v):
    best[name] = min(best.get(name, float("inf")), v)
for _ in range(rounds):
    for prog, args, key in [("one-O3", ["table", "9"], "ns_per_step_min"),
                            ("one-native", ["table", "9"], "ns_per_step_min"),
                            ("one-native", ["trig", "5"], "ns_per_step_min"),
                            ("lanes1-native", ["9"], "ns_per_step_per_case_min"),
                            ("lanes8-native", ["9"], "ns_per_step_per_case_min"),
                            ("lanes16-native", ["9"], "ns_per_step_per_case_min"),
                            ("lanes16-fast", ["9"], "ns_per_step_per_case_min"),
                            ("lanes32-fast", ["9"], "ns_per_step_per_case_min")]:
        r = json.loads(subprocess.run([f"{out}/{prog}", *args], capture_output=True, text=True, check=True).stdout)
        keep(f"C {prog} {args[0] if prog.startswith('one') else ''}".strip(), r[key])
    for mode in ["summaries", "kernels"]:
        text = subprocess.run([bench, "5", mode], capture_output=True, text=True, check=True).stdout
        for line in text.splitlines():
            m = re.match(r"\| (.*?), fastest of \d+ \| ([0-9.]+) ns", line)
            if m:
                keep("heligear " + m.group(1), float(m.group(2)))
one = best["heligear summary path, one case"]
wide = best["heligear summary path, 8 cases, 8 lanes"]
rows = [
    ("heligear, one case (summary path)", one, None),
    ("C one case, table, gcc -O3", best["C one-O3 table"], one),
    ("C one case, table, gcc -O3 -march=native", best["C one-native table"], one),
    ("C one case, sin/cos at every stage, -march=native", best["C one-native trig"], one),
    ("C one case as one lane of the batch code, -O3 -march=native", best["C lanes1-native"], one),
    ("heligear, 8 cases in one batch (summary path, 8 lanes)", wide, None),
    ("heligear, 8 cases in one batch (summary path, 4 lanes)", best["heligear summary path, 8 cases, 4 lanes"], None),
    ("heligear, kernel alone, 8 lanes", best["heligear kernel only, 8 lanes"], None),
    ("C 8 lanes, -O3 -march=native (512-bit)", best["C lanes8-native"], wide),
    ("C 16 lanes, -O3 -march=native (512-bit)", best["C lanes16-native"], wide),
    ("C 16 lanes, -O3 -march=native -ffast-math (512-bit)", best["C lanes16-fast"], wide),
    ("C 32 lanes, -O3 -march=native -ffast-math (512-bit)", best["C lanes32-fast"], wide),
]
print(f"fastest of {rounds} alternating rounds; ns per RK4 step per case")
print("| program | ns/step/case | C / heligear |")
print("|---|---|---|")
for name, v, ref in rows:
    print(f"| {name} | {v:.2f} | {'' if ref is None else f'{v / ref:.2f}'} |")
PY
