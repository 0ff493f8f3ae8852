"""Every combination of the SCARA paper's binary readings against Table 2.

Run: python examples/scara_readings.py [--points N]

The SCARA paper is ambiguous in six places that change the energy (see
docs/model-notes.md, SCARA sections 4, 6, 9-12).  Each is a discrete
modelling option of ``robots/data/scara.toml``; no number is fitted.  This
script evaluates all 2^6 = 64 combinations on the paper's grid with the
checks of ``taskenergy reproduce scara`` and prints one markdown row per
combination, best first (largest |E_min error| over the four laws), so that
the choice of the ``paper`` variant can be seen and re-checked.
"""

from __future__ import annotations

import argparse
import itertools

from taskenergy.reproduce import reproduce

#: option -> (physically consistent default, the other reading)
READINGS = {
    "motor3_mount": ("link2", "quill"),
    "friction_side": ("motor", "joint"),
    "back_emf": ("kt", "printed"),
    "regen_efficiency": ("lossy", "printed"),
    "gear_efficiency": ("lossy", "printed"),
    "link_inertia": ("disc", "rod"),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=None, help="grid values per variable (default: the paper's)")
    args = ap.parse_args()

    rows = []
    for values in itertools.product(*READINGS.values()):
        overrides = dict(zip(READINGS, values))
        rep = reproduce("scara", variant=None, points=args.points, overrides=overrides)
        errors = [100 * r.rel_error("E_min") for r in rep.rows]
        passed = sum(ok for _, ok in rep.claims())
        rows.append((max(map(abs, errors)), values, errors, passed, len(rep.claims())))
    rows.sort(key=lambda row: row[0])

    print("| " + " | ".join(READINGS) + " | E_min error per law [%] | claims passed |")
    print("|" + "---|" * (len(READINGS) + 2))
    for _, values, errors, passed, total in rows:
        errs = ", ".join(f"{e:+.1f}" for e in errors)
        print("| " + " | ".join(values) + f" | {errs} | {passed}/{total} |")


if __name__ == "__main__":
    main()
