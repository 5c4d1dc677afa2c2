"""qcd for notebooks: the library of the `qcd` command, not its CLI.

    import qcd
    case = qcd.load_case("cases/t1_pfoid.yaml")     # or a dict, validated like a file
    run = qcd.simulate(case)                         # numpy columns + summary.json's document
    run["x"], run.t, run.summary["metrics"]["x"]["rmse"]
    cert = qcd.certify(qcd.load_case("cases/certify/paper_mass20.yaml"))
    cert.verdict, cert["paving"]
    mc = qcd.montecarlo("cases/falsify/paper_pfoid.yaml", runs=20)   # montecarlo.json
    qcd.fracop(np.ones(1000), order=-0.5, dt=1e-3)                  # SPEC §6's operators on arrays

Every analysis returns a qcd.Result: its document is the JSON the CLI's
command writes (SPEC §10: bounds.json, certificate.json, design.json, …)
as a dict, `result["key"]` or `result.key`, with a readable repr; it
iterates, `len()`s and `.items()`s like that dict.

Errors: bad input raises qcd.InputError (a ValueError) with the CLI's
message, naming the file (a dictionary case is "<dict N>" under its
base_dir), line and key; an output that cannot be written qcd.OutputError;
a case file that does not exist FileNotFoundError; a synthesis or fit that
ran but has no usable result (the CLI's exit status 3) qcd.NoResultError.

Long calls release the GIL and, like the CLI, print their progress on
stderr (progress=False silences them). Ctrl-C (KeyboardInterrupt) stops
them as the CLI's Ctrl-C does, keeping what they have: the call raises
qcd.Interrupted (a KeyboardInterrupt) whose `.result` is the partial
result ("partial": True).

Arrays: Run.array and the columns run["x"] are views of the run's own
buffer (writable; writing changes what the Run returns next, never the
library's state). Arrays given to the library (qcd.metrics, identify's
data) are copied at the call.
"""
import errno as _errno
import json as _json
import math as _math
import os as _os

from . import _qcd
from ._qcd import InputError, NoResultError, OutputError

__all__ = ["Case", "Run", "Result", "Interrupted", "InputError", "NoResultError", "OutputError", "load_case", "simulate",
           "metrics", "reproduce", "bound", "certify", "falsify", "montecarlo", "synthesize", "fit", "design",
           "identify", "export", "fracop", "__version__"]

#: The project version (CMakeLists.txt's `project(qcd VERSION …)`), as `qcd version` prints it.
__version__ = _qcd.__version__

Case = _qcd.Case


class Interrupted(KeyboardInterrupt):
    """Raised when Ctrl-C stopped a call; `.result` is what it had (partial)."""

    def __init__(self, result):
        super().__init__("interrupted; the partial result is in .result")
        self.result = result


class Result:
    """The document of one analysis (a dict, as the CLI writes it) and its text.

    `result["key"]`, `result.key`, `"key" in result`; iterating, `len`,
    `keys()`, `items()`, `values()` and `get()` behave as on the dict
    (`result.document`)."""

    def __init__(self, kind, document, text):
        self.kind = kind
        self.document = document
        self.text = text

    def __getitem__(self, key):
        return self.document[key]

    def __contains__(self, key):
        return key in self.document

    def __getattr__(self, key):
        if key.startswith("_") or key in ("kind", "document", "text"):
            raise AttributeError(key)
        try:
            return self.document[key]
        except KeyError:
            raise AttributeError(f"{self.kind} result has no field '{key}'; fields: {', '.join(self.document)}")

    def __iter__(self):
        """The document's keys, as iterating the dict does."""
        return iter(self.document)

    def __len__(self):
        return len(self.document)

    def keys(self):
        """The document's keys (a dict view)."""
        return self.document.keys()

    def items(self):
        """The document's (key, value) pairs (a dict view)."""
        return self.document.items()

    def values(self):
        """The document's values (a dict view)."""
        return self.document.values()

    def get(self, key, default=None):
        """The document's value of `key`, or `default`."""
        return self.document.get(key, default)

    @property
    def partial(self):
        """True when Ctrl-C stopped the call: the document is what it had."""
        return bool(self.document.get("partial", False))

    def __repr__(self):
        head = self.text.strip().splitlines()
        shown = "\n  ".join(head[:8]) + ("\n  …" if len(head) > 8 else "")
        return f"<qcd.Result {self.kind}{' PARTIAL' if self.partial else ''}:\n  {shown}>"


class Run:
    """A simulated run: trajectory.csv's columns as numpy views, summary.json's document."""

    def __init__(self, data):
        self._data = data
        self.columns = list(data.columns)
        self.summary = data.summary
        self._index = {name: i for i, name in enumerate(self.columns)}

    @property
    def array(self):
        """rows × columns float64, a view of the run's buffer (writable)."""
        return self._data.array

    def __getitem__(self, name):
        """One column, a strided view of `array`."""
        if name not in self._index:
            raise KeyError(f"no column '{name}'; columns: {', '.join(self.columns)}")
        return self._data.array[:, self._index[name]]

    def __contains__(self, name):
        return name in self._index

    def to_dict(self):
        """{column: 1-D view}."""
        a = self._data.array
        return {name: a[:, i] for i, name in enumerate(self.columns)}

    @property
    def t(self):
        """The time column (s)."""
        return self["t"]

    @property
    def status(self):
        """summary.json's status: "ok" or "diverged" (a flyaway is a result, with no metrics)."""
        return self.summary["status"]

    @property
    def metrics(self):
        """summary.json's SPEC §7 metrics per channel."""
        return self.summary["metrics"]

    @property
    def partial(self):
        """True when Ctrl-C stopped the run: the rows are those flown."""
        return bool(self.summary.get("partial", False))

    def __len__(self):
        return self._data.array.shape[0]

    def __repr__(self):
        return (f"<qcd.Run {self.summary.get('controller', 'open_loop')}: {self.status}"
                f"{' PARTIAL' if self.partial else ''}, {len(self)} rows × {len(self.columns)} columns\n"
                f"  {self._data.text.strip()}>")


def _yaml_text(value):
    """A dictionary case as YAML text (JSON is YAML): floats in their shortest
    round-trip form, so that the case reads back the same numbers."""

    def plain(v):
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if hasattr(v, "tolist"):  # numpy scalars and arrays
            return plain(v.tolist())
        if isinstance(v, float) and not _math.isfinite(v):
            return repr(v)  # the loader names the key: expected a finite number
        return v

    return _json.dumps(plain(value), indent=2, ensure_ascii=False, allow_nan=False)


def load_case(source, base_dir=None):
    """A case from a YAML file's path or from a dict with the same keys.

    A dict is validated exactly as the file would be (same checks, same
    messages; they name "<dict N>" and a line of `case.text`). Relative paths
    inside it (gains files, input CSVs, logs) resolve against `base_dir`
    (default: the working directory). A path that is no file raises
    FileNotFoundError; a case that is not valid qcd.InputError."""
    if isinstance(source, dict):
        return _qcd.case_from_text(_yaml_text(source), _os.fspath(base_dir) if base_dir is not None else ".")
    if isinstance(source, (str, _os.PathLike)):
        if base_dir is not None:
            raise InputError("qcd.load_case: base_dir applies to a dict case; a file's paths resolve against its folder")
        path = _os.fspath(source)
        if not _os.path.isfile(path):
            raise FileNotFoundError(_errno.ENOENT, f"qcd.load_case: no case file '{path}'", path)
        return _qcd.case_from_path(path)
    raise InputError(f"qcd.load_case: expected a path or a dict, found {type(source).__name__}")


def _case(case):
    return case if isinstance(case, Case) else load_case(case)


def _finish(kind, answer):
    document, text, interrupted = answer
    result = Result(kind, document, text)
    if interrupted:
        raise Interrupted(result)
    return result


def simulate(case):
    """Runs the case (closed- or open-loop) as `qcd simulate` does: every row of
    its trajectory.csv, bit for bit, and summary.json's document."""
    data, interrupted = _qcd.simulate(_case(case))
    run = Run(data)
    if interrupted:
        raise Interrupted(run)
    return run


def metrics(t, reference, output, input=None, *, kind="automatic", settle_band=0.02, steady_window=1.0,
            residual_window=3.0, regulation_scale=0.0):
    """SPEC §7 metrics of one channel from arrays (copied): rise, overshoot,
    settling, steady-state error, RMSE, effort, chattering, residual oscillation."""
    return _qcd.metrics(t, reference, output, input, kind, settle_band, steady_window, residual_window,
                        regulation_scale)


def _seed_case_path(scenario, cases_dir):
    if _os.path.sep in str(scenario) or str(scenario).endswith(".yaml"):
        return _os.fspath(scenario)
    folders = [cases_dir] if cases_dir else [_os.path.join("cases", "paper"),
                                            _os.path.join(_os.path.dirname(__file__), "paper"),
                                            _os.path.join(_qcd_source_dir(), "cases", "paper")]
    for folder in folders:
        if folder and _os.path.isfile(_os.path.join(folder, scenario + ".yaml")):
            return _os.path.join(folder, scenario + ".yaml")
    raise InputError(f"qcd.reproduce: no seed scenario '{scenario}.yaml' in {', '.join(f for f in folders if f)}")


def _qcd_source_dir():
    try:
        from ._build import SOURCE_DIR
        return SOURCE_DIR
    except ImportError:
        return ""


def reproduce(scenario, cases_dir=None):
    """One seed scenario (a cases/paper file, by stem or path): its cells of the
    seed's tables with the seed's number, ours and the difference."""
    return _finish("reproduce", _qcd.reproduce(_seed_case_path(scenario, cases_dir)))


def bound(case, progress=True):
    """d⁺ per channel (bounds.json): Ipopt's local maxima and the interval upper bound."""
    return _finish("bound", _qcd.bound(_case(case), bool(progress)))


def certify(case, progress=True):
    """The certificate over the case's box (certificate.json)."""
    return _finish("certify", _qcd.certify(_case(case), bool(progress)))


def falsify(case, progress=True):
    """The search for counterexamples of the case's requirements (falsification.json's fields)."""
    return _finish("falsify", _qcd.falsify(_case(case), bool(progress)))


def montecarlo(case, runs=1000, sampling="sobol", threads=0, progress=True):
    """Runs drawn from the case's falsification space, as `qcd montecarlo`
    (montecarlo.json's document: failure probabilities with Clopper–Pearson
    95 % intervals, metric percentiles; no runs.csv or report). `sampling`
    "sobol" or "random"; `threads` 0: the case's falsification.threads."""
    return _finish("montecarlo", _qcd.montecarlo(_case(case), int(runs), str(sampling), int(threads), bool(progress)))


def fit(case, data=None, progress=True):
    """Gains and fractional orders fitted to a recorded response, as `qcd
    synthesize CASE --fit DATA.csv` (fit.json's document and `gains`). `data`:
    the CSV's path (columns t, the states, x_ref, y_ref, z_ref); None: the
    case's fit.data."""
    return _finish("fit", _qcd.fit(_case(case), "" if data is None else _os.fspath(data), bool(progress)))


def fracop(f, order, dt, kind="rl", method="gl", tol=1e-6):
    """SPEC §6's fractional operator of `order` (< 0: the integral of order
    −order) applied to f sampled at t = 0, dt, 2 dt, …, as `qcd fracop`:
    kind "rl" or "caputo"; method gl, gl_short, oustaloup, oustaloup_refined
    or soe (tolerance `tol`). Returns a float64 array of f's length (f is copied)."""
    return _qcd.fracop(f, float(order), str(kind), str(method), float(dt), float(tol))


def synthesize(case, progress=True):
    """Gain synthesis over the case's scenarios: costs, parameters, the gains (and gains.yaml's text)."""
    return _finish("synthesize", _qcd.synthesize(_case(case), bool(progress)))


def design(case, progress=True):
    """SPEC §12's certified design loop (design.json, with the gains and the final certificate)."""
    return _finish("design", _qcd.design(_case(case), bool(progress)))


def identify(case, data=None, validate=(), progress=True):
    """Vehicle parameters from flight logs (identification.json, with the
    held-out predictions of the case's identification.validation and of each
    CSV in `validate`, as `qcd identify --validate`). `data`: a CSV path, or a
    dict of 1-D arrays under the case's column names (copied); none when the
    case lists its logs (identification.logs)."""
    if data is not None and not isinstance(data, dict):
        data = _os.fspath(data)
    return _finish("identify", _qcd.identify(_case(case), data, [_os.fspath(v) for v in validate], bool(progress)))


def export(case, out, *, target="c", precision="double", horizon=600.0, allow_diverging=False):
    """The case's controller as C flight code with test vectors in `out`
    (as `qcd export`; `case` may also be a controller file's path, SPEC §14,
    exported exactly as the file has it); returns the files written. A check
    flight that diverges raises InputError unless `allow_diverging`."""
    if isinstance(case, Case):
        return _qcd.export(case.path, _os.fspath(out), target, precision, float(horizon), bool(allow_diverging))
    if isinstance(case, dict):
        case = load_case(case)  # registered while this call holds it
        return _qcd.export(case.path, _os.fspath(out), target, precision, float(horizon), bool(allow_diverging))
    return _qcd.export(_os.fspath(case), _os.fspath(out), target, precision, float(horizon), bool(allow_diverging))
