"""Smoke test of an installed heligear wheel (run by scripts/test-wheel.sh).

    python -I scripts/wheel_smoke.py /abs/path/to/configs/baseline.toml

Run from outside the source tree, so that ``import heligear`` finds the
installed package: it must come from this interpreter's environment and load
the stable-ABI extension (``_heligear.abi3.so``). Simulates the baseline
config cut short (20 transient and 16 recorded mesh periods) and checks that
the torsional RMS acceleration is finite and positive.
"""

import math
import os
import sys


def main() -> int:
    if len(sys.argv) != 2 or not os.path.isabs(sys.argv[1]):
        print("usage: wheel_smoke.py /absolute/path/to/baseline.toml", file=sys.stderr)
        return 2
    config_path = sys.argv[1]

    import heligear
    import heligear._heligear as ext

    package_dir = os.path.dirname(os.path.realpath(heligear.__file__))
    prefix = os.path.realpath(sys.prefix)
    if not package_dir.startswith(prefix + os.sep):
        print(f"heligear imported from {package_dir}, not from {prefix}", file=sys.stderr)
        return 1
    ext_name = os.path.basename(ext.__file__ or "")
    if not ext_name.endswith(".abi3.so"):
        print(f"extension module is {ext_name!r}, not a stable-ABI .abi3.so", file=sys.stderr)
        return 1

    config = heligear.load_config(config_path)
    config.set("solver.transient_mesh_periods", 20)
    config.set("solver.recorded_mesh_periods", 16)
    result = heligear.simulate(config)
    rms = result.summary["torsional_rms_g"]
    if not (isinstance(rms, float) and math.isfinite(rms) and rms > 0.0):
        print(f"torsional_rms_g = {rms!r}: not a finite positive float", file=sys.stderr)
        return 1

    py = ".".join(str(v) for v in sys.version_info[:3])
    print(
        f"heligear {heligear.__version__} on CPython {py} ({ext_name}): "
        f"torsional_rms_g = {rms:.6g}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
