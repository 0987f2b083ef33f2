#!/usr/bin/env python3
"""Scoop against LIGGGHTS 3.8 on one insertion, from the same bed.

A steel plate is pushed horizontally at constant speed into a bed of ore
spheres that Scoop settled; both codes start from the same positions at
rest, without contact history, with the same materials, walls, plate and
time step, under each rolling model. insertion.sh drives the steps:

  insertion.py prepare DIR           plate.stl and Scoop's bed scene
  insertion.py convert DIR BED.vtk   the settled bed into LIGGGHTS' bed.data
                                     and one Scoop scene per case
  insertion.py compare DIR           the table (DIR/insertion.md and .json)

Only the standard library, so that a clean Debian needs nothing but python3.
"""

import json
import math
import os
import sys

# The bed, the plate and the drive (m, s, m/s).
LENGTH, WIDTH, HEIGHT = 0.30, 0.12, 0.14
RADIUS, SPREAD = 0.005, 0.05
BED_REGION = ([0.065, 0.006, 0.006], [0.294, 0.114, 0.09])
PLATE_X = 0.03
PLATE_Y = (0.02, 0.10)
PLATE_Z = (0.003, 0.10)
DT = 2e-5
SETTLE_BED_S = 2.0
SETTLE_S = 0.05
INSERT_S = 0.6
VX = 0.15
WINDOW_S = 0.01
# Replicas: the plate moved across the channel by these (m), half a
# diameter, so that each meets other grains; both codes run each.
REPLICA_DY = [0.0, -0.005, 0.005]

ORE = {"name": "ore", "density_kg_m3": 3940.0, "shear_modulus_pa": 5.0e7, "poisson_ratio": 0.25}
STEEL = {"name": "steel", "density_kg_m3": 7850.0, "shear_modulus_pa": 1.0e10, "poisson_ratio": 0.30}

# (case, Scoop's rolling_model, Scoop's mu_r ore-ore and ore-steel,
#  LIGGGHTS' rolling_friction, LIGGGHTS' mu_r ore-ore and ore-steel)
CASES = [
    ("none", "constant_torque", 0.0, 0.0, "off", 0.0, 0.0),
    ("epsd", "epsd", 0.15, 0.05, "epsd2", 0.15, 0.05),
    ("cdt", "cdt", 0.15, 0.05, "cdt", 0.15, 0.05),
    # the torque per pair contact equal (cdt's lever is R*, half of R_i)
    ("constant_torque_vs_cdt", "constant_torque", 0.15, 0.05, "cdt", 0.30, 0.05),
]


def steps(seconds):
    return round(seconds / DT)


def interactions(mu_oo, mu_os):
    return [
        {"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.9, "rolling_friction": mu_oo},
        {"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": mu_os},
    ]


def planes():
    return [
        {"name": "x0", "point_m": [0.0, 0.0, 0.0], "normal": [1, 0, 0], "material": "steel"},
        {"name": "x1", "point_m": [LENGTH, 0.0, 0.0], "normal": [-1, 0, 0], "material": "steel"},
        {"name": "y0", "point_m": [0.0, 0.0, 0.0], "normal": [0, 1, 0], "material": "steel"},
        {"name": "y1", "point_m": [0.0, WIDTH, 0.0], "normal": [0, -1, 0], "material": "steel"},
        {"name": "floor", "point_m": [0.0, 0.0, 0.0], "normal": [0, 0, 1], "material": "steel"},
    ]


def plate(motion, replica):
    return {
        "name": "plate",
        "material": "steel",
        "geometry": {"stl": {"path": "plate_r%d.stl" % replica}},
        "motion": motion,
    }


def scene(name, description, rolling_model, mu_oo, mu_os, duration, particles, motion, replica=0):
    return {
        "name": name,
        "description": description,
        "gravity_m_s2": [0.0, 0.0, -9.81],
        "materials": [ORE, STEEL],
        "interactions": interactions(mu_oo, mu_os),
        "rolling_model": rolling_model,
        "domain": {"min_m": [0.0, 0.0, 0.0], "max_m": [LENGTH, WIDTH, HEIGHT]},
        "time": {"duration_s": duration, "output_interval_s": WINDOW_S, "dt_s": DT},
        "planes": planes(),
        "meshes": [plate(motion, replica)],
        "particles": [particles],
    }


def write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def prepare(out):
    # the bed settles against a plate across the whole channel, so that no
    # grain lies where a replica's plate will be; replica k's plate is k
    plates = [(PLATE_Y[0] + dy, PLATE_Y[1] + dy) for dy in REPLICA_DY] + [(0.0, WIDTH)]
    for k, (y0, y1) in enumerate(plates):
        z0, z1 = PLATE_Z
        a, b, c, d = [PLATE_X, y0, z0], [PLATE_X, y1, z0], [PLATE_X, y1, z1], [PLATE_X, y0, z1]
        lines = ["solid plate"]
        for tri in ([a, b, c], [a, c, d]):
            lines += ["  facet normal -1 0 0", "    outer loop"]
            lines += ["      vertex %.6f %.6f %.6f" % tuple(v) for v in tri]
            lines += ["    endloop", "  endfacet"]
        lines.append("endsolid plate")
        write(os.path.join(out, "plate_r%d.stl" % k), "\n".join(lines) + "\n")
    bed = scene(
        "insertion bed",
        "Ore spheres settling in a channel of five planes, a fixed steel plate at its -x end: "
        "the bed both codes start from (benches/liggghts/insertion.sh).",
        "constant_torque",
        0.15,
        0.05,
        SETTLE_BED_S,
        {
            "lattice": {
                "material": "ore",
                "region": {"min_m": BED_REGION[0], "max_m": BED_REGION[1]},
                "radius_m": RADIUS,
                "radius_spread": SPREAD,
                "count": 100000,
            }
        },
        "fixed",
        len(REPLICA_DY),
    )
    bed["time"]["output_interval_s"] = 0.5
    write(os.path.join(out, "bed.json"), json.dumps(bed, indent=1) + "\n")


def read_vtk(path):
    """Positions and radii of a Scoop particles VTK file (ASCII POLYDATA)."""
    with open(path) as f:
        tokens = f.read().split("\n")
    i = next(k for k, l in enumerate(tokens) if l.startswith("POINTS "))
    n = int(tokens[i].split()[1])
    pos = [tuple(float(v) for v in tokens[i + 1 + k].split()) for k in range(n)]
    j = next(k for k, l in enumerate(tokens) if l.startswith("SCALARS radius"))
    radii = [float(tokens[j + 2 + k]) for k in range(n)]
    return pos, radii


def convert(out, vtk):
    pos, radii = read_vtk(vtk)
    n = len(pos)
    data = ["LIGGGHTS data file: Scoop's settled insertion bed", "", "%d atoms" % n, "2 atom types", ""]
    data += ["0.0 %r xlo xhi" % LENGTH, "0.0 %r ylo yhi" % WIDTH, "0.0 %r zlo zhi" % HEIGHT, "", "Atoms", ""]
    for k, ((x, y, z), r) in enumerate(zip(pos, radii)):
        data.append("%d 1 %.9e %r %.9e %.9e %.9e" % (k + 1, 2 * r, ORE["density_kg_m3"], x, y, z))
    write(os.path.join(out, "bed.data"), "\n".join(data) + "\n")
    params = [
        "variable dt equal %r" % DT,
        "variable settle equal %d" % steps(SETTLE_S),
        "variable insert equal %d" % steps(INSERT_S),
        "variable window equal %d" % steps(WINDOW_S),
        "variable vx equal %r" % VX,
        "variable length equal %r" % LENGTH,
        "variable width equal %r" % WIDTH,
    ]
    write(os.path.join(out, "params.in"), "\n".join(params) + "\n")
    particles = {
        "list": {
            "material": "ore",
            "particles": [{"position_m": list(p), "radius_m": r} for p, r in zip(pos, radii)],
        }
    }
    motion = {"linear": {"velocity_m_s": [VX, 0.0, 0.0], "start_s": SETTLE_S, "end_s": SETTLE_S + INSERT_S}}
    for case, model, mu_oo, mu_os, *_ in CASES:
        for k in range(len(REPLICA_DY)):
            s = scene(
                "insertion %s r%d" % (case, k),
                "The settled bed at rest, a plate pushed along +x into it (benches/liggghts/insertion.sh).",
                model,
                mu_oo,
                mu_os,
                SETTLE_S + INSERT_S,
                particles,
                motion,
                k,
            )
            write(os.path.join(out, "scoop_%s_r%d.json" % (case, k)), json.dumps(s) + "\n")
    print("convert: %d spheres" % n)


def scoop_windows(path):
    """(t_end, mean fx) per output interval from Scoop's timeseries.csv."""
    with open(path) as f:
        head = f.readline().strip().split(",")
        t, fx = head.index("t_s"), head.index("plate_mean_fx_N")
        return [(float(r[t]), float(r[fx])) for r in (l.strip().split(",") for l in f if l.strip())]


def liggghts_windows(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            step, fx, *_ = line.split()
            rows.append((int(step) * DT, float(fx)))
    return rows


def measures(windows):
    """The plate's work on the bed and its mean resistance over each third
    of the insertion (the force the bed exerts on the plate is along -x)."""
    inserting = [(t, -fx) for t, fx in windows if t > SETTLE_S + 1e-9 and t <= SETTLE_S + INSERT_S + 1e-9]
    work = sum(f * VX * WINDOW_S for _, f in inserting)
    third = len(inserting) // 3
    means = [sum(f for _, f in inserting[k * third:(k + 1) * third]) / third for k in range(3)]
    return {"work_J": work, "mean_force_N": means, "windows": len(inserting)}


def mean_sem(values):
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return m, math.nan
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1) / n)


def compare(out):
    rows, table = [], []
    for case, model, mu_oo, mu_os, lmodel, lmu_oo, lmu_os in CASES:
        runs = []
        for k in range(len(REPLICA_DY)):
            scoop_csv = os.path.join(out, "scoop_%s_r%d" % (case, k), "timeseries.csv")
            liggghts_txt = os.path.join(out, "force_%s_r%d.txt" % (case, k))
            if os.path.exists(os.path.join(out, "scoop_%s_r%d" % (case, k), "summary.json")) and os.path.exists(
                liggghts_txt + ".done"
            ):
                runs.append((measures(scoop_windows(scoop_csv)), measures(liggghts_windows(liggghts_txt))))
        if not runs:
            continue
        sw = mean_sem([s["work_J"] for s, _ in runs])
        gw = mean_sem([g["work_J"] for _, g in runs])
        ratio = sw[0] / gw[0]
        # the ratio's error from both means' standard errors
        ratio_err = ratio * math.hypot(sw[1] / sw[0], gw[1] / gw[0]) if len(runs) > 1 else math.nan
        thirds = [
            mean_sem([s["mean_force_N"][t] for s, _ in runs])[0] / mean_sem([g["mean_force_N"][t] for _, g in runs])[0]
            for t in range(3)
        ]
        rows.append({
            "case": case,
            "replicas": len(runs),
            "scoop": {"rolling_model": model, "rolling_friction": [mu_oo, mu_os],
                      "work_J": [s["work_J"] for s, _ in runs], "mean_force_N": [s["mean_force_N"] for s, _ in runs]},
            "liggghts": {"rolling_friction": lmodel, "coefficientRollingFriction": [lmu_oo, lmu_os],
                         "work_J": [g["work_J"] for _, g in runs], "mean_force_N": [g["mean_force_N"] for _, g in runs]},
            "work_ratio": ratio,
            "work_ratio_sem": ratio_err,
            "mean_force_ratio_by_thirds": thirds,
        })
        table.append(
            "| %s (Scoop `%s` %g/%g, LIGGGHTS `%s` %g/%g) | %d | %.3f ± %.3f J | %.3f ± %.3f J | %.3f ± %.3f | %s |" % (
                case, model, mu_oo, mu_os, lmodel, lmu_oo, lmu_os, len(runs), gw[0], gw[1], sw[0], sw[1],
                ratio, ratio_err, " / ".join("%.2f" % r for r in thirds),
            )
        )
    head = [
        "Plate %.0f mm wide pushed %.0f mm at %.2f m/s into the bed; the plate's work (mean ± standard error over "
        "the replicas) and the ratio of the codes' mean forces over each third of the insertion."
        % (1000 * (PLATE_Y[1] - PLATE_Y[0]), 1000 * VX * INSERT_S, VX),
        "",
        "| rolling friction (ore-ore/ore-steel) | replicas | LIGGGHTS work | Scoop work | Scoop / LIGGGHTS | "
        "mean force ratio by thirds |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    write(os.path.join(out, "insertion.md"), "\n".join(head + table) + "\n")
    write(os.path.join(out, "insertion.json"), json.dumps({"cases": rows}, indent=1) + "\n")
    print("\n".join(head + table))


def cases():
    """One line per run for insertion.sh: name, LIGGGHTS' model and
    coefficients, the plate's file."""
    for case, model, mu_oo, mu_os, lmodel, lmu_oo, lmu_os in CASES:
        for k in range(len(REPLICA_DY)):
            print("%s_r%d %s %s %s %s plate_r%d.stl" % (case, k, case, lmodel, lmu_oo, lmu_os, k))


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "prepare" and len(sys.argv) == 3:
        prepare(sys.argv[2])
    elif cmd == "convert" and len(sys.argv) == 4:
        convert(sys.argv[2], sys.argv[3])
    elif cmd == "compare" and len(sys.argv) == 3:
        compare(sys.argv[2])
    elif cmd == "cases":
        cases()
    else:
        sys.exit(__doc__)
