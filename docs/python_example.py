"""qcd from Python, notebook style (issue 23): simulate the seed's helix,
plot it when matplotlib is there, and certify a box of vehicles.

    PYTHONPATH=build/python python3 docs/python_example.py      # from the source tree

ctest runs this file (python.example), so it stays in step with the module.
"""
import os

import numpy as np

import qcd

# A case as a dictionary: the same keys, checks and messages as a YAML file.
helix = qcd.load_case({
    "name": "helix_seed_gains",
    "vehicle": "paper",
    "duration": 50.0,
    "dt_ctrl": 0.001,
    "controller": {"type": "pfoid_smc_bs", "nominal_vehicle": "paper", "switching": "tanh",
                   "boundary_layer": 1.0, "gains": "seed"},
    "trajectory": {"type": "helix", "radius": 1.0, "omega": 0.5, "climb_rate": 0.1, "psi": 0},
    "disturbances": {"aero_amplitude": 1.0, "sensor_amplitude": 1.0, "external_scale": 0.1, "seed": 4},
})
print(helix)

run = qcd.simulate(helix)  # releases the GIL; Ctrl-C raises qcd.Interrupted with the partial run
print(run)
err = np.hypot(run["x"] - run["x_ref"], run["y"] - run["y_ref"])
print(f"horizontal tracking error: RMS {np.sqrt(np.mean(err**2)):.4f} m, max {err.max():.4f} m;"
      f" summary.json's RMSE x {run.metrics['x']['rmse']:.4f} m")

try:
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
    print("matplotlib is not installed: no figure")
if plt is not None:
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(run["x_ref"], run["y_ref"], run["z_ref"], "--", label="reference")
    ax.plot(run["x"], run["y"], run["z"], label="PFOID-SMC-BS, seed gains")
    ax.legend()
    fig.savefig("helix.png", dpi=120)
    print("wrote helix.png")

# Certify the sliding-mode inequalities over a box of vehicles (a case file
# with bound and certify sections: SMC-BS, mass ±10 %, starting k_z = 2); the
# result is certificate.json's document.
here = os.path.dirname(os.path.abspath(__file__))
small = os.path.join(here, "..", "tests", "loop", "cases", "design_small.yaml")
cert = qcd.certify(small)
print(cert)
print(f"verdict: {cert.verdict}; share of the box where the selected forms hold: {cert.volume['holds']:.3f}")

# The certified design loop on the same box: gains that hold on all of it.
designed = qcd.design(small)
print(designed)
assert designed.status == "achieved" and designed.certificate["verdict"] == "holds", designed
print(f"design: {designed.status}, z gains {designed.gains['z']}, certificate {designed.certificate['verdict']}")
