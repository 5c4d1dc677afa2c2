"""Tests of the qcd Python module (issue 23), run by ctest from the source
tree with PYTHONPATH at the build's python/ and QCD_BIN the qcd executable.
Each compares the module with something independent of it: the CLI's files
of the same case, a YAML twin, a closed form, the seed's table."""
import csv
import json
import math
import os
import re
import subprocess
import threading
import time
import _thread

import numpy as np
import pytest

import qcd

SOURCE = os.environ.get("QCD_SOURCE_DIR", os.getcwd())
QCD_BIN = os.environ.get("QCD_BIN", "qcd")
HERE = os.path.dirname(os.path.abspath(__file__))


def src(*parts):
    return os.path.join(SOURCE, *parts)


def cli(*args):
    done = subprocess.run([QCD_BIN, *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def read_csv(path):
    """trajectory.csv as (columns, float64 rows): float() reads %.17g back exactly."""
    with open(path) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def without(doc, *keys):
    """A JSON document without the fields that name files or time the run."""
    if isinstance(doc, dict):
        return {k: without(v, *keys) for k, v in doc.items() if k not in keys}
    if isinstance(doc, list):
        return [without(v, *keys) for v in doc]
    return doc


# --- simulate ---------------------------------------------------------------

@pytest.mark.parametrize("case", ["tests/python/cases/twin.yaml", "cases/open_loop/roll_step.yaml"])
def test_simulate_equals_the_cli_trajectory_bit_for_bit(case, tmp_path):
    cli("simulate", src(case), "--out", str(tmp_path), "--no-plots")
    columns, rows = read_csv(tmp_path / "trajectory.csv")
    run = qcd.simulate(qcd.load_case(src(case)))
    assert run.columns == columns
    assert run.array.shape == rows.shape
    assert np.array_equal(run.array, rows)  # every bit: %.17g round-trips
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert run.summary["status"] == summary["status"]
    assert run.summary["metrics"] == summary["metrics"]
    assert run.summary["trajectory_rows"] == summary["trajectory_rows"] == len(run)


TWIN = {
    "name": "twin",
    "description": "a short PFOID-SMC-BS climb, the dictionary twin of tests/python/cases/twin.yaml",
    "vehicle": "paper",
    "duration": 2.0,
    "dt_ctrl": 0.001,
    "substeps": 1,
    "controller": {"type": "pfoid_smc_bs", "nominal_vehicle": "paper", "switching": "tanh",
                   "boundary_layer": 1.0, "gains": "seed"},
    "trajectory": {"type": "step", "from": [0, 0, 0], "to": [0.5, 0.5, 1.0], "smoothing_time": 0, "psi": 0},
    "disturbances": {"aero_amplitude": 1.0, "sensor_amplitude": 1.0, "external_scale": 0.1, "seed": 7},
}


def test_a_dict_case_and_its_yaml_twin_give_identical_runs():
    from_dict = qcd.load_case(TWIN)
    from_file = qcd.load_case(src("tests/python/cases/twin.yaml"))
    assert from_dict.from_dict and not from_file.from_dict
    a, b = qcd.simulate(from_dict), qcd.simulate(from_file)
    assert np.array_equal(a.array, b.array)
    assert a.summary == b.summary
    assert a.status == "ok" and a.metrics["z"]["rmse"] > 0


def test_a_case_as_a_dict_flies_as_its_file():
    path = src("cases/paper/t2_pfoid_smc_bs_wind_sen0p1.yaml")  # helix, wind, seed gains
    d = qcd.load_case(path).to_dict()
    assert d["controller"]["gains"]["x"]["k"] == 20 and d["disturbances"]["external_scale"] == 0.1
    a = qcd.simulate(qcd.load_case(d, base_dir=os.path.dirname(path)))
    b = qcd.simulate(path)
    assert np.array_equal(a.array, b.array) and a.summary == b.summary
    d["disturbances"]["seed"] += 1  # edited, it is another run
    assert not np.array_equal(qcd.simulate(qcd.load_case(d)).array, b.array)


def test_a_bad_key_raises_the_files_message():
    bad = dict(TWIN, controller=dict(TWIN["controller"], gainz="seed"))
    with pytest.raises(qcd.InputError) as from_dict:
        qcd.load_case(bad)
    text = src("tests/python/cases/twin.yaml")
    with open(text) as f:
        yaml = f.read().replace("gains: seed", "gains: seed\n  gainz: seed")
    path = os.path.join(HERE, "cases", "bad_twin.yaml.tmp")
    with open(path, "w") as f:
        f.write(yaml)
    try:
        with pytest.raises(qcd.InputError) as from_file:
            qcd.load_case(path)
    finally:
        os.remove(path)
    assert "controller.gainz" in str(from_dict.value)
    assert isinstance(from_dict.value, ValueError)
    # The same message after the place (file:line:column) each names.
    tail = lambda e: re.sub(r"^.*?:\d+:\d+: ", "", str(e.value))
    assert tail(from_dict).startswith("unknown key 'controller.gainz'")
    assert tail(from_dict) == tail(from_file)
    assert str(from_dict.value).startswith(os.path.join(".", "<dict "))


def test_a_value_out_of_range_names_its_key():
    with pytest.raises(qcd.InputError, match="dt_ctrl"):
        qcd.load_case(dict(TWIN, dt_ctrl=-1.0))
    with pytest.raises(qcd.InputError, match="duration"):
        qcd.load_case(dict(TWIN, duration=float("nan")))


def test_run_columns_are_views_of_the_run():
    run = qcd.simulate(qcd.load_case(TWIN))
    x = run["x"]
    assert x.base is not None and not x.flags.owndata
    x[3] = 42.0  # documented: a view, writing changes the Run's data
    assert run["x"][3] == 42.0 and run.array[3, run.columns.index("x")] == 42.0
    assert qcd.simulate(qcd.load_case(TWIN))["x"][3] != 42.0  # never the library's state
    del run
    assert x[3] == 42.0  # the view keeps the buffer alive


# --- metrics ----------------------------------------------------------------

def test_metrics_of_a_first_order_step_response():
    tau, dt = 0.5, 1e-4
    t = np.arange(0.0, 10.0 + dt / 2, dt)
    r = np.ones_like(t)
    y = 1.0 - np.exp(-t / tau)
    m = qcd.metrics(t, r, y, kind="step")
    # 10–90 % rise τ ln 9, 2 % settling τ ln 50 (to the sampling step).
    assert m["rise_time"] == pytest.approx(tau * math.log(9.0), abs=2 * dt)
    assert m["settling_time"] == pytest.approx(tau * math.log(50.0), abs=2 * dt)
    assert m["overshoot"] == pytest.approx(0.0, abs=1e-12)
    # RMSE of e = exp(−t/τ): sqrt(τ (1 − e^(−2T/τ)) / (2T)).
    assert m["rmse"] == pytest.approx(math.sqrt(tau * (1 - math.exp(-40.0)) / 20.0), rel=1e-3)
    with pytest.raises(qcd.InputError, match="kind"):
        qcd.metrics(t, r, y, kind="ramp")


# --- reproduce --------------------------------------------------------------

def test_reproduce_one_seed_scenario_against_its_table():
    res = qcd.reproduce("t1_pfoid_smc_bs_nominal_sen0p1", cases_dir=src("cases", "paper"))
    assert res["table"] == 3 and res["controller"] == "PFOIDSMCBS" and res["status"].startswith("ok")
    # The seed's numbers are those of its table ...
    with open(src("cases", "paper", "table3_trajectory1.csv")) as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))][1:]
    seed = {(r[0].strip(), c): float(r[4 + k]) for r in rows
            if r[1].strip() == "PFOIDSMCBS" and r[2].strip() == "nominal" and int(r[3]) == 0
            for k, c in enumerate(["x", "y", "z", "phi", "theta", "psi"])}
    assert len(res["cells"]) == len(seed)
    run = qcd.simulate(qcd.load_case(src("cases", "paper", "t1_pfoid_smc_bs_nominal_sen0p1.yaml")))
    for cell in res["cells"]:
        assert cell["seed"] == seed[(cell["metric"], cell["channel"])]
        # ... ours are the run's own metrics, and the difference is ours − seed
        assert cell["ours"] == run.metrics[cell["channel"]][cell["metric"]]
        if cell["ours"] is not None:
            assert cell["difference"] == cell["ours"] - cell["seed"]


# --- bound, certify, falsify, design: the CLI's documents ---------------------

SMALL = "tests/loop/cases/design_small.yaml"


def test_bound_equals_the_cli(tmp_path):
    cli("bound", src(SMALL), "--out", str(tmp_path))
    mine = qcd.bound(src(SMALL))
    theirs = json.loads((tmp_path / "bounds.json").read_text())
    assert without(mine.document, "seconds") == without(theirs, "seconds")
    assert mine["channels"]["z"]["upper"] >= mine["channels"]["z"]["lower"] > 0
    assert "bound" in repr(mine)


def test_certify_equals_the_cli(tmp_path):
    cli("certify", src(SMALL), "--out", str(tmp_path))
    mine = qcd.certify(qcd.load_case(src(SMALL)))
    theirs = json.loads((tmp_path / "certificate.json").read_text())
    assert without(mine.document, "seconds", "wall_seconds") == without(theirs, "seconds", "wall_seconds")
    assert mine.verdict == theirs["verdict"]


GENTLE = {  # tests/verify/cases/falsify_gentle.yaml with the 'near' band tightened to 5 mm
    "name": "falsify_tight",
    "vehicle": {"preset": "paper", "actuator": {"kind": "ideal", "speed_lag": 0.02}},
    "duration": 12.0,
    "controller": {"type": "smc_bs", "nominal_vehicle": "paper", "switching": "sign",
                   "gains": {c: {"lambda": l, "k": k, "eta": 1} for c, l, k in
                             [("x", 2, 20), ("y", 2, 20), ("z", 2, 20), ("phi", 1, 19), ("theta", 1, 19),
                              ("psi", 3, 20)]}},
    "trajectory": {"type": "step", "from": [0, 0, 0], "to": [1, 1, 1], "smoothing_time": 0, "psi": 0},
    "disturbances": {"aero_amplitude": 0, "sensor_amplitude": 0, "external_scale": 0, "seed": 1},
    "requirements": [{"name": "settle_z", "formula": "settle(z, 2 %, 8 s)"},
                     {"name": "near", "formula": "always[10, 12] pos_err <= 0.005"}],
    "falsification": {"space": {"m": {"relative": 0.02}, "initial": {"x": [-0.02, 0.02]}}, "screen": 6,
                      "starts": 1, "iterations": 2, "budget": {"simulations": 20, "seconds": 120}, "seed": 3,
                      "threads": 2},
}


def test_falsify_finds_what_the_cli_finds(tmp_path):
    # The CLI reads the dictionary's own YAML text (JSON is YAML) from a file.
    case = qcd.load_case(GENTLE)
    (tmp_path / "case.yaml").write_text(case.text)
    cli("falsify", str(tmp_path / "case.yaml"), "--out", str(tmp_path / "out"), "--no-plots")
    mine = qcd.falsify(case)
    theirs = json.loads((tmp_path / "out" / "falsification.json").read_text())
    # The CLI's document, apart from the counterexample file it writes.
    assert without(mine.document, "trajectory", "seconds", "case") == without(theirs, "trajectory", "seconds", "case")
    assert mine["requirements"]["near"]["counterexample"] is True
    assert mine["requirements"]["near"]["worst_robustness"] < 0
    assert mine["requirements"]["settle_z"]["counterexample"] is False
    assert theirs["requirements"]["near"]["trajectory"] and mine["requirements"]["near"]["trajectory"] is None


def test_design_equals_the_cli(tmp_path):
    cli("design", src(SMALL), "--out", str(tmp_path))
    mine = qcd.design(src(SMALL))
    theirs = json.loads((tmp_path / "design.json").read_text())
    assert mine["status"] == theirs["status"] == "achieved"
    assert mine["rounds"] == theirs["rounds"]
    # The gains are gains.yaml's: a case flying the controller file (SPEC §14,
    # the whole law) and one with the module's gains inline in the design
    # case's settings fly the same run, bit for bit.
    controller = {"type": "smc_bs", "nominal_vehicle": "paper", "switching": "tanh", "boundary_layer": 0.5}
    by_file = dict(TWIN, controller=str(tmp_path / "gains.yaml"))
    inline = dict(TWIN, controller=dict(controller, gains=mine["gains"]))
    assert np.array_equal(qcd.simulate(by_file).array, qcd.simulate(inline).array)
    assert mine["certificate"]["verdict"] == json.loads((tmp_path / "certificate.json").read_text())["verdict"]


# --- identify: arrays and the CSV -------------------------------------------

def test_identify_from_arrays_equals_identify_from_the_csv():
    case = qcd.load_case(src("cases/identify/crazyflie_log10_test.yaml"))
    path = src("data/crazyflie/log10_30_66.csv")
    with open(path) as f:
        reader = csv.reader(f)
        header = next(reader)
        columns = np.array([[float(v) for v in row] for row in reader]).T
    arrays = {name: columns[i] for i, name in enumerate(header)}
    a = qcd.identify(case, data=arrays)
    b = qcd.identify(case, data=path)
    assert without(a.document, "seconds", "data") == without(b.document, "seconds", "data")
    assert a["data"] == ["data (arrays)"] or a["data"] == "data (arrays)"
    # A column missing: the message names it and the columns given.
    del arrays["acc_z_mps2"]
    with pytest.raises(qcd.InputError, match="acc_z_mps2"):
        qcd.identify(case, data=arrays)
    arrays["acc_z_mps2"] = columns[header.index("acc_z_mps2")].copy()
    arrays["acc_z_mps2"][100] = float("nan")
    with pytest.raises(qcd.InputError, match="row 101"):
        qcd.identify(case, data=arrays)


def test_identify_with_validation_equals_the_cli(tmp_path):
    case = src("cases/identify/crazyflie_log10_test.yaml")
    data, held_out = src("data/crazyflie/log10_30_66.csv"), src("data/crazyflie/log15_52_92.csv")
    cli("identify", case, "--data", data, "--validate", held_out, "--out", str(tmp_path))
    theirs = json.loads((tmp_path / "identification.json").read_text())
    mine = qcd.identify(case, data=data, validate=[held_out])
    assert without(mine.document, "seconds") == without(theirs, "seconds", "vehicle_file")
    assert mine["validation"][0]["samples"] > 0 and mine["warnings"] == theirs["warnings"]
    assert "validation log15_52_92" in mine.text and repr(mine).startswith("<qcd.Result identify:")


# --- export -----------------------------------------------------------------

def test_export_writes_what_the_cli_writes(tmp_path):
    case = src("tests/python/cases/twin.yaml")
    cli("export", case, "--target", "c", "--out", str(tmp_path / "cli"))
    files = qcd.export(case, tmp_path / "py", precision="float")
    names = sorted(os.path.basename(f) for f in files)
    assert names == sorted(os.listdir(tmp_path / "cli"))
    assert (tmp_path / "py" / "qcd_vectors.txt").read_text() == (tmp_path / "cli" / "qcd_vectors.txt").read_text()
    assert "float" in (tmp_path / "py" / "qcd_controller.h").read_text()
    with pytest.raises(qcd.InputError, match="precision"):
        qcd.export(case, tmp_path / "x", precision="half")
    # A controller file (a synthesis's gains.yaml) exports as the CLI exports it.
    cli("synthesize", src("tests/app/cases/synthesis_small.yaml"), "--out", str(tmp_path / "synth"))
    gains = tmp_path / "synth" / "gains.yaml"
    for flags in ((), ("--allow-diverging",)):
        done = subprocess.run([QCD_BIN, "export", str(gains), "--target", "c", "--out", str(tmp_path / "gcli"), *flags],
                              capture_output=True, text=True)
        if done.returncode == 0:
            break
        assert done.returncode == 2 and "refusing to export a controller whose check flight diverges" in done.stderr
    qcd.export(str(gains), tmp_path / "gpy", allow_diverging=bool(flags))
    assert (tmp_path / "gpy" / "qcd_vectors.txt").read_text() == (tmp_path / "gcli" / "qcd_vectors.txt").read_text()
    assert (tmp_path / "gpy" / "qcd_controller.h").read_text() == (tmp_path / "gcli" / "qcd_controller.h").read_text()
    if flags:  # the Python call refuses it as the CLI does
        with pytest.raises(qcd.InputError, match="check flight diverges"):
            qcd.export(str(gains), tmp_path / "gpy2")


# --- KeyboardInterrupt ------------------------------------------------------

def test_keyboard_interrupt_during_a_synthesis_returns_a_partial_result():
    case = qcd.load_case(src("cases/synthesis/pfoid_default.yaml"))  # about 100 s in full
    fired = []

    def interrupt():
        fired.append(time.monotonic())
        _thread.interrupt_main()

    timer = threading.Timer(3.0, interrupt)
    timer.start()
    with pytest.raises(KeyboardInterrupt) as e:
        qcd.synthesize(case)
    back = time.monotonic()
    timer.cancel()
    assert fired, "the synthesis ended before the interrupt"
    assert back - fired[0] < 2.0
    assert isinstance(e.value, qcd.Interrupted)
    result = e.value.result
    assert result.partial and result["partial"] is True
    assert "PARTIAL" in repr(result)
    assert set(result["gains"]) == {"phi", "theta", "psi", "z", "x", "y"}


# --- issue 35: version, docstrings, missing files, Result as a dict ----------

def test_version_is_the_cmake_project_version():
    with open(src("CMakeLists.txt")) as f:
        version = re.search(r"project\(qcd\s+VERSION\s+([0-9.]+)", f.read()).group(1)
    assert qcd.__version__ == version
    assert cli("version").stdout.startswith("qcd " + version + " ")


def test_every_public_name_has_a_docstring():
    assert qcd.__doc__ and qcd._qcd.__doc__
    missing = []
    for name in qcd.__all__:
        if name == "__version__":
            continue
        obj = getattr(qcd, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if isinstance(obj, type):
            for attr, member in vars(obj).items():
                if attr.startswith("_") or attr in ("kind", "document", "text"):
                    continue
                if not (getattr(member, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{attr}")
    for attr in dir(qcd._qcd):
        member = getattr(qcd._qcd, attr)
        doc = (member.__doc__ or "").strip()
        if isinstance(member, type(qcd._qcd.simulate)):
            doc = "\n".join(doc.split("\n")[1:]).strip()  # pybind11 puts the signature first
        if not attr.startswith("_") and callable(member) and not doc:
            missing.append(f"_qcd.{attr}")
    assert not missing, "no docstring: " + ", ".join(missing)


def test_a_missing_case_file_raises_file_not_found(tmp_path):
    missing = tmp_path / "no_such_case.yaml"
    with pytest.raises(FileNotFoundError) as e:
        qcd.load_case(missing)
    assert e.value.filename == str(missing) and str(missing) in str(e.value)
    with pytest.raises(FileNotFoundError):
        qcd.simulate(str(missing))
    # The CLI says the same with its exit status 2 (bad input).
    done = subprocess.run([QCD_BIN, "simulate", str(missing), "--out", str(tmp_path / "out")], capture_output=True)
    assert done.returncode == 2


def test_a_result_iterates_like_its_dict():
    res = qcd.reproduce("t1_pfoid_smc_bs_nominal_sen0p1", cases_dir=src("cases", "paper"))
    doc = res.document
    assert isinstance(doc, dict) and len(doc) > 3
    assert list(res) == list(doc) == list(res.keys())
    assert list(res.items()) == list(doc.items())
    assert list(res.values()) == list(doc.values())
    assert len(res) == len(doc) and dict(res.items()) == doc
    assert {k: res[k] for k in res} == doc


# --- issue 35: montecarlo, fit, fracop --------------------------------------

MONTECARLO = "tests/app/cases/montecarlo_threshold.yaml"  # P(fail) = 0.7 in closed form


def test_montecarlo_equals_the_cli(tmp_path):
    cli("montecarlo", src(MONTECARLO), "--runs", "40", "--out", str(tmp_path), "--no-plots")
    theirs = json.loads((tmp_path / "montecarlo.json").read_text())
    mine = qcd.montecarlo(src(MONTECARLO), runs=40, progress=False)
    assert mine.document == theirs
    low = mine["requirements"]["low_start"]
    assert low["runs"] == 40 and low["ci95"][0] <= 0.7 <= low["ci95"][1]
    # Random draws are another campaign, the thread count is not.
    assert qcd.montecarlo(src(MONTECARLO), runs=40, threads=1, progress=False).document == theirs
    assert qcd.montecarlo(src(MONTECARLO), runs=40, sampling="random", progress=False).document != theirs
    with pytest.raises(qcd.InputError, match="sampling"):
        qcd.montecarlo(src(MONTECARLO), runs=4, sampling="grid")


FIT_TRUTH = {
    "name": "fit_truth",
    "vehicle": {"preset": "paper", "actuator": {"kind": "ideal", "speed_lag": 0.02}},
    "duration": 1.0,
    "dt_ctrl": 0.001,
    "controller": {"type": "smc_bs", "nominal_vehicle": "paper", "switching": "tanh", "boundary_layer": 1.0,
                   "gains": {"all": {"lambda": 2, "k": 5, "eta": 1}, "z": {"lambda": 3, "k": 5, "eta": 1}}},
    "trajectory": {"type": "step", "from": [0, 0, 0], "to": [0, 0, 1], "smoothing_time": 0, "psi": 0},
    "disturbances": {"aero_amplitude": 0, "sensor_amplitude": 0, "external_scale": 0, "seed": 1},
}


def test_fit_recovers_the_gain_that_flew_the_data_as_the_cli_does(tmp_path):
    # The data: a run with z.lambda = 3; the fit starts from 2.
    run = qcd.simulate(FIT_TRUTH)
    names = ["t", "phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot", "z", "z_dot", "x", "x_dot", "y", "y_dot",
             "x_ref", "y_ref", "z_ref"]
    data = tmp_path / "data.csv"
    with open(data, "w") as f:
        f.write(",".join(names) + "\n")
        for row in np.column_stack([run[n] for n in names]):
            f.write(",".join("%.17g" % v for v in row) + "\n")
    start = dict(FIT_TRUTH, name="fit_start",
                 controller=dict(FIT_TRUTH["controller"], gains={"all": {"lambda": 2, "k": 5, "eta": 1}}),
                 fit={"free": {"z": ["lambda"]}, "states": ["z", "z_dot"], "gradient_check": False})
    case_file = tmp_path / "fit.yaml"
    case_file.write_text(json.dumps(start))  # JSON is YAML
    mine = qcd.fit(str(case_file), data, progress=False)
    assert mine["parameters"]["z.lambda"]["initial"] == 2
    assert mine["parameters"]["z.lambda"]["value"] == pytest.approx(3.0, rel=1e-4)
    assert mine["gains"]["z"]["lambda"] == mine["parameters"]["z.lambda"]["value"]
    cli("synthesize", str(case_file), "--fit", str(data), "--out", str(tmp_path / "out"))
    theirs = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert without(mine.document, "seconds", "gains") == without(theirs, "seconds")


@pytest.mark.parametrize("order", [-0.5, -1.3])
def test_fracop_integral_of_one_is_the_closed_form_and_the_clis(order):
    dt, n = 1e-3, 2001
    f = np.ones(n)
    value = qcd.fracop(f, order=order, dt=dt, kind="rl", method="gl")
    t = np.arange(n) * dt
    a = -order
    exact = t ** a / math.gamma(a + 1)  # I^a 1 = t^a / Γ(a + 1)
    assert value.shape == (n,) and value.dtype == np.float64
    # GL's weights of f = 1 sum to Γ(k + a + 1) / (Γ(a + 1) k!) h^a = t^a/Γ(a + 1) (1 + a(a + 1)/(2k) + …):
    # within twice that first-order term from the 100th sample on.
    k = np.arange(100, n)
    assert np.all(np.abs(value[k] - exact[k]) / exact[k] <= a * (a + 1) / k)
    assert abs(value[-1] - exact[-1]) / exact[-1] < 2e-3
    text = "t,f\n" + "".join("%.17g,1\n" % x for x in t)
    done = subprocess.run([QCD_BIN, "fracop", "--order", str(order), "--kind", "rl", "--method", "gl", "--dt", str(dt)],
                          input=text, capture_output=True, text=True, check=True)
    theirs = np.array([float(line.split(",")[1]) for line in done.stdout.splitlines()[1:]])
    assert np.array_equal(value, theirs)
    with pytest.raises(qcd.InputError, match="method"):
        qcd.fracop(f, order=order, dt=dt, method="euler")


def test_a_synthesis_without_a_usable_result_raises_no_result_error_as_the_cli_exits_3(tmp_path):
    # The CLI's exit status 3 (tests/design/test_synthesize_cli.cpp) is qcd.NoResultError here,
    # with the same reason: the start diverges (0.5 m climb step beyond a 0.2 m position-error limit).
    text = open(os.path.join(SOURCE, "tests", "app", "cases", "synthesis_small.yaml")).read()
    text = text.replace("duration: 2.0\n", "duration: 2.0\nlimits: {position_error: 0.2}\n")
    path = tmp_path / "case.yaml"
    path.write_text(text)
    with pytest.raises(qcd.NoResultError) as e:
        qcd.synthesize(str(path), progress=False)
    assert "no usable result: the starting gains cannot be evaluated" in str(e.value)
    assert "scenario climb_and_turn diverges at t = 0.002 s with them" in str(e.value)
    assert issubclass(qcd.NoResultError, RuntimeError)
