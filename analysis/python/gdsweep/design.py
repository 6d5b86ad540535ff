"""Design search over a sweep store: `gdsweep design PLAN.toml -o DIR` (sweeps/README.md "Design search").

    python3 -m gdsweep.design PLAN.toml -o DIR [--threads N] [--binary GDSWEEP]
    import gdsweep.design; r = gdsweep.design.open_design("DIR")     # the report as a dict

A plan with a [design] section names free scene keys with their ranges, an operating band (U_r or U
values x f values x seeds), an objective (a stored run quantity reduced over the band: the band mean
of eta by default, to be maximised), constraints (no run of the band `chaotic`; optional bounds on
band reductions of other quantities; how an `undetermined` verdict counts) and a budget (designs
evaluated and/or CPU seconds of runs). The optimiser is Optuna's TPE sampler (Debian python3-optuna),
seeded, with its constraints_func, asked and told in batches: each batch's designs are written as
ordinary [[points]] of one sweep plan (every design evaluated so far, and the presets on the same
band) and run by `gdsweep sweep` in DIR/sweep, whose store keeps every run, resumes after any stop
and never runs a stored point again.

Resume is by replay: the study lives in memory only. A rerun asks the seeded sampler again; it
proposes the same designs in the same order as long as it is told the same results, and those are
read back from the store (DEM runs are deterministic and bit-identical whatever the thread count),
so a search stopped anywhere (SIGKILL included) goes on where it stopped and evaluates no run twice,
and a rerun from scratch makes the same choices.
"""
import argparse
import fcntl
import hashlib
import json
import math
import re
import os
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
import warnings
from difflib import get_close_matches

EXIT_OK, EXIT_FAILURE, EXIT_BAD, EXIT_IO, EXIT_STOPPED, EXIT_BUSY = 0, 1, 2, 4, 5, 6

PRESETS = ("flat", "cone", "obstacles")
# Numeric result columns of the store's summary (sweeps/run_columns.hpp); an objective or bound may
# name any of them (tests/sweeps/test_design.py checks this list against a real store).
RESULT_COLUMNS = ("A_F", "phi_F", "A_G", "phi_G", "eta", "mass_ratio", "A_G_over_g", "periods",
                  "energy_relative_residual", "chaos_period", "chaos_K", "lyapunov_per_period", "wall_time_s")
# Band keys: set by the band, not free.
_BAND_KEYS = ("U", "U_r", "f", "seed", "drive.amplitude", "drive.amplitude_r", "drive.frequency", "geometry", "name")
_GOOD_STATUS = ("completed", "converged_early")
_REDUCE = {"mean": lambda v: sum(v) / len(v), "min": min, "max": max}


class DesignError(Exception):
    """A plan error: the key, its value and the rule it breaks (exit code 2)."""

    def __init__(self, key, value, rule):
        super().__init__(f"{key} = {value}: {rule}")
        self.key, self.value, self.rule = key, value, rule


def _show(v):
    if isinstance(v, dict):
        return "{...}"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    return repr(v)


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _check_keys(table, where, allowed):
    for k, v in table.items():
        if k not in allowed:
            near = get_close_matches(k, allowed, n=1)
            raise DesignError(f"{where}.{k}", _show(v), "unknown key" + (f"; did you mean {near[0]}?" if near else "")
                              + f" (valid: {', '.join(allowed)})")


def _table(parent, key, where, required=False):
    v = parent.get(key)
    if v is None:
        if required:
            raise DesignError(f"{where}.{key}" if where else key, "(missing)", "a design plan needs this table")
        return {}
    if not isinstance(v, dict):
        raise DesignError(f"{where}.{key}" if where else key, _show(v), "must be a table")
    return v


# ---- the plan ---------------------------------------------------------------------------------

class PlanRefused(DesignError):
    """The engine's own rule, as `gdsweep sweep --dry-run` states it (key = value: rule)."""

    def __init__(self, message):
        Exception.__init__(self, message)
        self.key, self.value, self.rule = "", "", message


class Param:
    """A free scene key: kind 'float', 'int' or 'categorical'."""

    def __init__(self, key, kind, low=None, high=None, log=False, step=None, choices=None):
        self.key, self.kind, self.low, self.high, self.log, self.step, self.choices = key, kind, low, high, log, step, choices

    def distribution(self):
        import optuna
        if self.kind == "categorical":
            return optuna.distributions.CategoricalDistribution(self.choices)
        if self.kind == "int":
            return optuna.distributions.IntDistribution(self.low, self.high, log=self.log)
        return optuna.distributions.FloatDistribution(self.low, self.high, log=self.log, step=self.step)

    def clean(self, v):
        """The value a design uses: a stepped float on its grid without Optuna's rounding noise
        (0.35000000000000003 -> 0.35), an integer as int."""
        if self.kind == "int":
            return int(v)
        if self.kind == "float" and self.step is not None:
            return float(f"{v:.12g}")
        return v

    def describe(self):
        if self.kind == "categorical":
            return {"key": self.key, "kind": self.kind, "choices": list(self.choices)}
        d = {"key": self.key, "kind": self.kind, "range": [self.low, self.high]}
        if self.log:
            d["log"] = True
        if self.step is not None:
            d["step"] = self.step
        return d


def _parse_param(key, spec):
    where = f"design.params.{key}"
    if key in _BAND_KEYS or key.startswith("drive."):
        raise DesignError(where, _show(spec), "the band sets U, f and seed (and a design is named by the search); "
                          "a free key is any other scene key")
    if not isinstance(spec, dict):
        raise DesignError(where, _show(spec), "must be { range = [low, high] } (optional integer, log, step) or { choices = [...] }")
    if "choices" in spec:
        _check_keys(spec, where, ["choices"])
        c = spec["choices"]
        if not isinstance(c, list) or len(c) < 1:
            raise DesignError(where + ".choices", _show(c), "must be a non-empty list of values")
        if any(isinstance(x, (dict, list)) for x in c):
            raise DesignError(where + ".choices", _show(c), "each choice must be a number, string or boolean")
        if len({json.dumps(x) for x in c}) != len(c):
            raise DesignError(where + ".choices", _show(c), "the choices must be distinct")
        return Param(key, "categorical", choices=tuple(c))
    _check_keys(spec, where, ["range", "integer", "log", "step"])
    r = spec.get("range")
    if not isinstance(r, list) or len(r) != 2 or not all(_number(x) for x in r):
        raise DesignError(where + ".range", _show(r) if r is not None else "(missing)", "must be [low, high], two finite numbers")
    low, high = r
    if not low < high:
        raise DesignError(where + ".range", _show(r), "needs low < high")
    integer = spec.get("integer", isinstance(low, int) and isinstance(high, int))
    if not isinstance(integer, bool):
        raise DesignError(where + ".integer", _show(integer), "must be true or false")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise DesignError(where + ".log", _show(log), "must be true or false")
    if log and low <= 0:
        raise DesignError(where + ".range", _show(r), "a log range needs low > 0")
    step = spec.get("step")
    if integer:
        if low != int(low) or high != int(high):
            raise DesignError(where + ".range", _show(r), "an integer parameter needs whole-number ends")
        if step is not None:
            raise DesignError(where + ".step", _show(step), "an integer parameter takes no step (its step is 1)")
        return Param(key, "int", int(low), int(high), log=log)
    if step is not None:
        if not _number(step) or step <= 0:
            raise DesignError(where + ".step", _show(step), "must be a number > 0")
        if log:
            raise DesignError(where + ".step", _show(step), "a log range takes no step (Optuna)")
        n = (high - low) / step
        if abs(n - round(n)) > 1e-9 * max(1.0, abs(n)):
            raise DesignError(where + ".step", _show(step), f"must divide the range {_show(r)} into whole steps")
    return Param(key, "float", float(low), float(high), log=log, step=float(step) if step is not None else None)


def _number_list(v, where, positive=True):
    vals = v if isinstance(v, list) else [v]
    if not vals or not all(_number(x) for x in vals) or (positive and not all(x > 0 for x in vals)):
        raise DesignError(where, _show(v), "must be a non-empty list of " + ("positive " if positive else "") + "numbers")
    if len(set(vals)) != len(vals):
        raise DesignError(where, _show(v), "the values must be distinct")
    return [float(x) for x in vals]


class Spec:
    """A design plan: the sweep part (name, base, [set], [checkpoint]) and its [design]."""


def parse_plan(text, origin="plan"):
    """The Spec of a design plan's text; DesignError on any broken rule (nothing is written)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise DesignError(origin, "(the file)", f"is not valid TOML: {e}") from None
    for k in ("axes", "points", "continuation"):
        if k in data:
            raise DesignError(k, _show(data[k]), "a design plan has no [axes], [[points]] or [continuation]: "
                              "the band ([design.band]) and the designs the search proposes make its runs")
    top = ["name", "base", "set", "checkpoint", "design"]
    for k, v in data.items():
        if k not in top:
            near = get_close_matches(k, top, n=1)
            raise DesignError(k, _show(v), "unknown plan key" + (f" (did you mean {near[0]}?)" if near else "")
                              + "; a design plan has: name, base, [set], [checkpoint], [design]")
    d = _table(data, "design", "", required=True)
    _check_keys(d, "design", ["seed", "sampler", "batch", "startup_trials", "presets", "params", "band",
                              "objective", "constraints", "budget"])
    s = Spec()
    s.text = text
    s.name = data.get("name", os.path.splitext(os.path.basename(origin))[0])
    if not isinstance(s.name, str) or not s.name:
        raise DesignError("name", _show(s.name), "must be a non-empty string")
    s.base = data.get("base", "flat")
    if not isinstance(s.base, str) or not s.base:
        raise DesignError("base", _show(s.base), "must be a preset name or a scene file")
    s.set = _table(data, "set", "")
    s.checkpoint = _table(data, "checkpoint", "")
    s.seed = d.get("seed", 0)
    if not isinstance(s.seed, int) or isinstance(s.seed, bool) or s.seed < 0:
        raise DesignError("design.seed", _show(s.seed), "must be an integer >= 0 (the sampler's seed)")
    s.sampler = d.get("sampler", "tpe")
    if s.sampler not in ("tpe", "random"):
        raise DesignError("design.sampler", _show(s.sampler), "must be \"tpe\" (Optuna's TPE with constraints) or \"random\"")
    s.batch = d.get("batch", 2)
    if not isinstance(s.batch, int) or isinstance(s.batch, bool) or s.batch < 1:
        raise DesignError("design.batch", _show(s.batch), "must be an integer >= 1 (designs asked and run together)")
    s.startup = d.get("startup_trials", 10)
    if not isinstance(s.startup, int) or isinstance(s.startup, bool) or s.startup < 1:
        raise DesignError("design.startup_trials", _show(s.startup), "must be an integer >= 1 (random designs before TPE models)")
    s.presets = d.get("presets", list(PRESETS))
    if not isinstance(s.presets, list) or not all(isinstance(p, str) and p for p in s.presets) or len(set(s.presets)) != len(s.presets):
        raise DesignError("design.presets", _show(s.presets), "must be a list of distinct preset names or scene files ([] for none)")

    params = _table(d, "params", "design", required=True)
    if not params:
        raise DesignError("design.params", "{}", "needs at least one free scene key")
    s.params = [_parse_param(k, v) for k, v in _flatten_params(params)]

    band = _table(d, "band", "design", required=True)
    _check_keys(band, "design.band", ["U_r", "U", "f", "seeds"])
    if ("U_r" in band) == ("U" in band):
        raise DesignError("design.band", _show(band), "needs the drive amplitudes as U_r (units of r) or U (m), one of them")
    s.amp_key = "U_r" if "U_r" in band else "U"
    s.amps = _number_list(band[s.amp_key], f"design.band.{s.amp_key}")
    if "f" not in band:
        raise DesignError("design.band.f", "(missing)", "the band needs its drive frequencies (Hz)")
    s.freqs = _number_list(band["f"], "design.band.f")
    seeds = band.get("seeds", [1])
    if isinstance(seeds, dict):
        _check_keys(seeds, "design.band.seeds", ["replicates", "first"])
        n, first = seeds.get("replicates"), seeds.get("first", 1)
        if not isinstance(n, int) or isinstance(n, bool) or n < 1 or not isinstance(first, int) or isinstance(first, bool):
            raise DesignError("design.band.seeds", _show(seeds), "{ replicates = N >= 1, first = S } with integers")
        seeds = list(range(first, first + n))
    if not isinstance(seeds, list) or not seeds or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds) \
            or len(set(seeds)) != len(seeds):
        raise DesignError("design.band.seeds", _show(seeds), "must be a list of distinct integers or { replicates = N, first = S }")
    s.seeds = seeds

    obj = _table(d, "objective", "design")
    _check_keys(obj, "design.objective", ["quantity", "direction", "reduce"])
    s.quantity = obj.get("quantity", "eta")
    _check_quantity(s.quantity, "design.objective.quantity")
    s.direction = obj.get("direction", "max")
    if s.direction not in ("max", "min"):
        raise DesignError("design.objective.direction", _show(s.direction), "must be \"max\" or \"min\"")
    s.reduce = obj.get("reduce", "mean")
    if s.reduce not in _REDUCE:
        raise DesignError("design.objective.reduce", _show(s.reduce), "must be \"mean\", \"min\" or \"max\" (over the band's runs)")

    con = _table(d, "constraints", "design")
    _check_keys(con, "design.constraints", ["no_chaotic", "undetermined", "max_undetermined_fraction", "bounds"])
    s.no_chaotic = con.get("no_chaotic", True)
    if not isinstance(s.no_chaotic, bool):
        raise DesignError("design.constraints.no_chaotic", _show(s.no_chaotic), "must be true or false")
    s.undetermined = con.get("undetermined", "infeasible")
    if s.undetermined not in ("infeasible", "feasible"):
        raise DesignError("design.constraints.undetermined", _show(s.undetermined),
                          "must be \"infeasible\" (an undetermined run counts as chaotic) or \"feasible\" (as not chaotic)")
    s.max_undetermined = con.get("max_undetermined_fraction", 0.25)
    if not _number(s.max_undetermined) or not 0 <= s.max_undetermined <= 1:
        raise DesignError("design.constraints.max_undetermined_fraction", _show(s.max_undetermined), "must be a number in [0, 1]")
    bounds = con.get("bounds", [])
    if not isinstance(bounds, list) or not all(isinstance(b, dict) for b in bounds):
        raise DesignError("design.constraints.bounds", _show(bounds), "must be an array of tables ([[design.constraints.bounds]])")
    s.bounds = []
    for i, b in enumerate(bounds):
        where = f"design.constraints.bounds[{i}]"
        _check_keys(b, where, ["quantity", "min", "max", "reduce"])
        q = b.get("quantity")
        _check_quantity(q, where + ".quantity")
        if ("min" in b) == ("max" in b):
            raise DesignError(where, _show(b), "needs one of min or max (two bounds: two tables)")
        side = "min" if "min" in b else "max"
        if not _number(b[side]):
            raise DesignError(f"{where}.{side}", _show(b[side]), "must be a finite number")
        red = b.get("reduce", side)  # the band's worst case by default
        if red not in _REDUCE:
            raise DesignError(where + ".reduce", _show(red), "must be \"mean\", \"min\" or \"max\"")
        s.bounds.append({"quantity": q, "side": side, "limit": float(b[side]), "reduce": red})
    if not s.no_chaotic and not s.bounds:
        s.constrained = False
    else:
        s.constrained = True

    bud = _table(d, "budget", "design", required=True)
    _check_keys(bud, "design.budget", ["evaluations", "cpu_s"])
    if not bud:
        raise DesignError("design.budget", "{}", "needs evaluations (designs) and/or cpu_s (CPU seconds of runs)")
    s.evaluations = bud.get("evaluations")
    if s.evaluations is not None and (not isinstance(s.evaluations, int) or isinstance(s.evaluations, bool) or s.evaluations < 1):
        raise DesignError("design.budget.evaluations", _show(s.evaluations), "must be an integer >= 1")
    s.cpu_s = bud.get("cpu_s")
    if s.cpu_s is not None and (not _number(s.cpu_s) or s.cpu_s <= 0):
        raise DesignError("design.budget.cpu_s", _show(s.cpu_s), "must be a number > 0 (CPU seconds of runs)")
    return s


def _flatten_params(params, prefix=""):
    """[design.params] keys: "section.key" = {...} or section = { key = {...} } alike."""
    out = []
    for k, v in params.items():
        key = prefix + k
        if isinstance(v, dict) and not ({"range", "choices"} & set(v)) and all(isinstance(x, dict) for x in v.values()) and v:
            out += _flatten_params(v, key + ".")
        else:
            out.append((key, v))
    return out


def _check_quantity(q, where):
    if not isinstance(q, str) or q not in RESULT_COLUMNS:
        near = get_close_matches(q, RESULT_COLUMNS, n=1) if isinstance(q, str) else []
        raise DesignError(where, _show(q), "must be a numeric result column of the store" +
                          (f"; did you mean {near[0]}?" if near else "") + f" ({', '.join(RESULT_COLUMNS)})")


def _quoted_key(k):
    return json.dumps(k)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # JSON string escapes are TOML basic-string escapes
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_quoted_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise DesignError("set", repr(v), "holds a value of a type a plan cannot hold")


def _leaves(table, prefix=""):
    for k, v in table.items():
        if isinstance(v, dict):
            yield from _leaves(v, prefix + k + ".")
        else:
            yield prefix + k, v


def design_name(spec, values):
    """A design's name: a hash of its free keys' values (the same design, the same runs)."""
    canon = json.dumps([[p.key, values[p.key]] for p in spec.params], sort_keys=False)
    return "design-" + hashlib.sha1(canon.encode()).hexdigest()[:12]


def band_points(spec):
    return [(a, f, s) for a in spec.amps for f in spec.freqs for s in spec.seeds]


def sweep_plan_text(spec, base_dir, designs):
    """The sweep plan of the presets and `designs` ([(name, values)]) on the band: ordinary [[points]]."""
    base = spec.base
    if base not in PRESETS and not os.path.isabs(base):
        base = os.path.abspath(os.path.join(base_dir, base))
    lines = ["# Written by gdsweep design from " + spec.name + ": the presets and every design evaluated so far on",
             "# the band, as ordinary points (do not edit: the next batch rewrites it).",
             f"name = {_toml_value(spec.name)}", f"base = {_toml_value(base)}", "", "[set]"]
    lines += [f"{_quoted_key(k)} = {_toml_value(v)}" for k, v in _leaves(spec.set)]
    if spec.checkpoint:
        lines += ["", "[checkpoint]"] + [f"{_quoted_key(k)} = {_toml_value(v)}" for k, v in spec.checkpoint.items()]
    for preset in spec.presets:
        geo = preset if preset in PRESETS or os.path.isabs(preset) else os.path.abspath(os.path.join(base_dir, preset))
        for a, f, sd in band_points(spec):
            lines += ["", "[[points]]", f"geometry = {_toml_value(geo)}", f"name = {_toml_value(preset_name(preset))}",
                      f"{spec.amp_key} = {_toml_value(a)}", f"f = {_toml_value(f)}", f"seed = {sd}"]
    for name, values in designs:
        for a, f, sd in band_points(spec):
            lines += ["", "[[points]]", f"name = {_toml_value(name)}"]
            lines += [f"{_quoted_key(p.key)} = {_toml_value(values[p.key])}" for p in spec.params]
            lines += [f"{spec.amp_key} = {_toml_value(a)}", f"f = {_toml_value(f)}", f"seed = {sd}"]
    return "\n".join(lines) + "\n"


def preset_name(preset):
    """The scene name of a preset's runs: the preset's own (its runs keep the ids of any sweep of it)."""
    return os.path.splitext(os.path.basename(preset))[0]


# ---- files, the binary ---------------------------------------------------------------------------

def _write_atomic(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _find_binary(explicit=None):
    if explicit:
        return explicit
    from ._sweep import _find_binary as find
    b, why = find()
    if b is None:
        raise DesignError("--binary", "(none)", why)
    return b


def _child_setup():
    """In the sweep process: a SIGTERM when the driver dies (so that a killed search leaves no
    orphan holding the folder: the sweep checkpoints and exits), and the default SIGPIPE."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class _Stop:
    """SIGINT/SIGTERM/SIGHUP: forwarded to the running sweep (it checkpoints and exits 5); no new batch starts."""

    def __init__(self):
        self.stopped, self.child = False, None
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, self._handle)

    def _handle(self, signum, _frame):
        self.stopped = True
        if self.child is not None and self.child.poll() is None:
            try:
                self.child.send_signal(signum)
            except OSError:
                pass


def validate_against_binary(spec, base_dir, binary):
    """Every free key's ends and choices, on the base, through `gdsweep sweep --dry-run` in a
    temporary folder: the engine's own rules (unknown key, wrong type) name the key; nothing in DIR."""
    probes = []
    lows = {p.key: (p.choices[0] if p.kind == "categorical" else p.low) for p in spec.params}
    probes.append(("probe-low", dict(lows)))
    for p in spec.params:
        for v in (p.choices[1:] if p.kind == "categorical" else [p.high]):
            vals = dict(lows)
            vals[p.key] = v
            probes.append((f"probe-{p.key}", vals))
    with tempfile.TemporaryDirectory(prefix="gdsweep-design-") as tmp:
        plan = os.path.join(tmp, "probe.toml")
        _write_atomic(plan, sweep_plan_text(spec, base_dir, probes))
        r = subprocess.run([binary, "sweep", plan, "-o", os.path.join(tmp, "probe"), "--dry-run"],
                           stdin=subprocess.DEVNULL, capture_output=True, text=True)
    if r.returncode != 0:
        # the engine's message names a key of the probe's points: say it of the design's free key
        msg = (r.stderr.strip() or r.stdout.strip()).replace(plan, "the design plan")
        msg = "\n".join(line for line in msg.splitlines() if line.strip())
        msg = re.sub(r"^gdsweep: error: ", "", msg.splitlines()[-1] if msg else "refused by gdsweep sweep")
        raise PlanRefused(re.sub(r"points\[\d+\]\.", "design.params.", msg))


# ---- results of the store ------------------------------------------------------------------------

def read_rows(sweep_dir):
    """{(name, amplitude, f, seed): row} of every run in the store (through gdsweep.open_sweep)."""
    from ._sweep import open_sweep, StaleStoreWarning
    if not os.path.exists(os.path.join(sweep_dir, "store.h5")):
        return {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        warnings.simplefilter("default", StaleStoreWarning)  # a store that could not be refreshed is said
        ds = open_sweep(sweep_dir, dims=["id"])
    cols = [c for c in ("name", "geometry", "U", "U_r", "f", "seed", "status", "reason", "chaos_verdict", "run_path")
            + RESULT_COLUMNS if c in ds.variables]
    data = {c: ds[c].values for c in cols}
    ids = ds["id"].values
    rows = {}
    for i, rid in enumerate(ids):
        row = {c: (data[c][i].item() if hasattr(data[c][i], "item") else data[c][i]) for c in cols}
        row["id"] = str(rid)
        key = (row.get("name", ""), _key_number(row.get("U_r")), _key_number(row.get("U")),
               _key_number(row.get("f")), int(row["seed"]) if _number(row.get("seed")) else None)
        row["cpu_s"] = _run_cpu_s(row)
        rows[key] = row
    return rows


_CPU_CACHE = {}


def _run_cpu_s(row):
    """The CPU seconds of a stored run: its run file's provenance@cpu_time_s (the CPU time of the
    run's thread in the session that finished it: a run resumed from a checkpoint counts its last
    session only), else its wall_time_s (a store without run files). Wall times of runs on a shared
    machine are several times their CPU time (4.4x in the search of the results page)."""
    rid, path = row["id"], row.get("run_path") or ""
    if rid in _CPU_CACHE:
        return _CPU_CACHE[rid]
    v = None
    if path and row.get("status") not in ("pending", "interrupted"):
        try:
            import h5py
            with h5py.File(path, "r") as f:
                v = float(f["provenance"].attrs["cpu_time_s"])
        except (OSError, KeyError, TypeError, ValueError):
            v = None
    if v is None:
        w = row.get("wall_time_s")
        return float(w) if _number(w) else 0.0
    _CPU_CACHE[rid] = v
    return v


def _key_number(v):
    return round(float(v), 9) if _number(v) else None


def _row_for(rows, spec, name, a, f, seed):
    for key, row in ((k, r) for k, r in rows.items() if k[0] == name and k[3] == _key_number(f) and k[4] == seed):
        if spec.amp_key == "U_r" and key[1] == _key_number(a):
            return row
        if spec.amp_key == "U" and key[2] == _key_number(a):
            return row
    return None


def band_rows(rows, spec, name):
    """The rows of a design's (or preset's) band runs, in band order; None for a point not stored."""
    out = []
    for a, f, sd in band_points(spec):
        row = _row_for(rows, spec, name, a, f, sd)
        out.append(row if row is not None and row.get("status") not in ("pending", "interrupted", "no run", "") else None)
    return out


def evaluate(spec, rows):
    """A design's result from its band rows: objective, constraint values (<= 0 feasible), margin, counts."""
    n = len(rows)
    failed = [r for r in rows if r["status"] not in _GOOD_STATUS]
    res = {"runs": n, "run_ids": [r["id"] for r in rows], "cpu_s": sum(r.get("cpu_s", 0.0) for r in rows)}
    verdicts = [str(r.get("chaos_verdict") or "") for r in rows]
    res["chaotic"] = sum(v == "chaotic" for v in verdicts)
    res["undetermined"] = sum(v == "undetermined" for v in verdicts)
    res["not_analysed"] = sum(v == "" and r["status"] in _GOOD_STATUS for v, r in zip(verdicts, rows))
    res["verdicts"] = verdicts
    if failed:
        res.update(status="failed", reason=f"{len(failed)} of {n} band runs did not complete: "
                   + "; ".join(sorted({f'{r["status"]}: {r.get("reason", "")}' for r in failed}))[:400],
                   objective=None, constraints=None, margin=None, feasible=False, verified=False)
        return res
    q = [float(r[spec.quantity]) for r in rows]
    if not all(math.isfinite(x) for x in q):
        res.update(status="failed", reason=f"{spec.quantity} is not finite in every band run", objective=None,
                   constraints=None, margin=None, feasible=False, verified=False)
        return res
    res["status"] = "evaluated"
    res["objective"] = _REDUCE[spec.reduce](q)
    cons, names = [], []
    unknown = res["undetermined"] + res["not_analysed"]
    if spec.no_chaotic:
        counted = res["chaotic"] + (unknown if spec.undetermined == "infeasible" else 0)
        cons.append(counted / n)  # the share of the band's runs that count as chaotic; 0: feasible
        names.append("chaotic_share")
    for b in spec.bounds:
        v = [float(r[b["quantity"]]) for r in rows]
        if not all(math.isfinite(x) for x in v):
            cons.append(math.inf)
        else:
            x = _REDUCE[b["reduce"]](v)
            scale = abs(b["limit"]) if b["limit"] != 0 else 1.0
            cons.append((x - b["limit"]) / scale if b["side"] == "max" else (b["limit"] - x) / scale)
        names.append(f"{b['quantity']}_{b['reduce']}_{b['side']}")
    res["constraints"] = dict(zip(names, cons))
    res["margin"] = 0.0 - max(cons) if cons else 0.0  # (0.0 - 0.0 is 0.0, where -0.0 would print as "-0")
    res["feasible"] = all(c <= 0 for c in cons)
    # an undetermined verdict taken as feasible: the design stands on runs whose verdict is unknown
    res["undetermined_share"] = unknown / n
    res["verified"] = not (spec.no_chaotic and spec.undetermined == "feasible" and res["undetermined_share"] > spec.max_undetermined)
    return res


def band_table(spec, rows):
    """Per band cell (amplitude, f): mean and seed scatter (sample std) of the objective, eta,
    m/m_p and A_G/g, and the seeds' verdicts."""
    cells = []
    for a in spec.amps:
        for f in spec.freqs:
            rs = [r for r, (aa, ff, _s) in zip(rows, band_points(spec)) if aa == a and ff == f]
            cell = {spec.amp_key: a, "f": f, "verdicts": [str(r.get("chaos_verdict") or "") for r in rs]}
            for q in dict.fromkeys((spec.quantity, "eta", "mass_ratio", "A_G_over_g")):
                v = [float(r.get(q, math.nan)) for r in rs]
                v = [x for x in v if math.isfinite(x)]
                cell[q] = sum(v) / len(v) if v else None
                cell[q + "_std"] = (math.sqrt(sum((x - cell[q]) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else None)
            cells.append(cell)
    return cells


def pareto_front(items, maximise):
    """The designs no other beats in both objective (better) and margin (larger): the trade-off front."""
    pts = [d for d in items if d["result"].get("objective") is not None]
    sign = 1.0 if maximise else -1.0
    front = []
    for d in pts:
        o, m = sign * d["result"]["objective"], d["result"]["margin"]
        dominated = any((sign * e["result"]["objective"] >= o and e["result"]["margin"] >= m) and
                        (sign * e["result"]["objective"] > o or e["result"]["margin"] > m) for e in pts)
        if not dominated:
            front.append(d)
    return sorted(front, key=lambda d: d["result"]["margin"])


# ---- the search ----------------------------------------------------------------------------------

def _make_study(spec):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)

    def constraints(trial):
        return trial.user_attrs.get("constraints", [1.0])

    if spec.sampler == "random":
        sampler = optuna.samplers.RandomSampler(seed=spec.seed)
    else:
        # multivariate: one joint density over the free keys rather than one per key. On the
        # synthetic response of tests/sweeps/test_design.py (48 designs, batches of 4) it finds the
        # constrained optimum exactly for 8 of seeds 1-10, the independent TPE for 2.
        sampler = optuna.samplers.TPESampler(seed=spec.seed, n_startup_trials=spec.startup, multivariate=True,
                                             constraints_func=constraints if spec.constrained else None)
    return optuna.create_study(direction="maximize" if spec.direction == "max" else "minimize", sampler=sampler)


def _tell(study, trial, spec, res):
    import optuna
    if res["objective"] is None:
        trial.set_user_attr("constraints", [1.0] * max(1, int(spec.no_chaotic) + len(spec.bounds)))
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        return
    cons = list(res["constraints"].values())
    if not res["verified"]:
        cons = [max(c, 1e-9) if i == 0 else c for i, c in enumerate(cons)]  # unverified counts as infeasible
    trial.set_user_attr("constraints", cons or [0.0])
    study.tell(trial, res["objective"])


def _budget_left(spec, n_done, cpu):
    if spec.evaluations is not None and n_done >= spec.evaluations:
        return 0
    if spec.cpu_s is not None and cpu >= spec.cpu_s:
        return 0
    return spec.batch if spec.evaluations is None else min(spec.batch, spec.evaluations - n_done)


def run_search(spec, plan_path, out_dir, binary, threads=None, log=print, sweep_args=()):
    """Runs (or resumes) the search in out_dir; returns (exit code, report)."""
    base_dir = os.path.dirname(os.path.abspath(plan_path))
    sweep_dir = os.path.join(out_dir, "sweep")
    os.makedirs(out_dir, exist_ok=True)
    # one search per folder (the kernel drops the lock when its holder dies, so a killed search never blocks its resume)
    lock = open(os.path.join(out_dir, ".design.lock"), "a+")
    try:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        lock.seek(0)
        log(f"gdsweep design: error: -o = {json.dumps(out_dir)}: is in use by another gdsweep design ({lock.read().strip()})")
        return EXIT_BUSY, None
    lock.seek(0)
    lock.truncate()
    lock.write(f"pid {os.getpid()}, started {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}\n")
    lock.flush()
    _write_atomic(os.path.join(out_dir, "design.toml"), spec.text)
    os.environ["GDSWEEP_BINARY"] = binary  # open_sweep refreshes a store behind its run files with it
    stop = _Stop()
    rows = read_rows(sweep_dir)
    study = _make_study(spec)
    dists = {p.key: p.distribution() for p in spec.params}
    evaluated, designs, cpu, t0 = [], [], 0.0, time.monotonic()
    counted_ids = set()
    reused = ran = 0
    presets_counted = not spec.presets
    code = EXIT_OK

    def need(names):
        return [n for n in names if any(r is None for r in band_rows(rows, spec, n))]

    presets_missing = need([preset_name(p) for p in spec.presets])
    while not stop.stopped:
        k = _budget_left(spec, len(evaluated), cpu)
        if k == 0:
            break
        batch = []
        for _ in range(k):
            trial = study.ask(dists)
            values = {p.key: p.clean(trial.params[p.key]) for p in spec.params}
            name = design_name(spec, values)
            batch.append((trial, name, values))
            if name not in [n for n, _v in designs]:
                designs.append((name, values))
        missing = need([n for _t, n, _v in batch]) + presets_missing
        if missing:
            plan_file = os.path.join(out_dir, "sweep-plan.toml")
            _write_atomic(plan_file, sweep_plan_text(spec, base_dir, designs))
            cmd = [binary, "sweep", plan_file, "-o", sweep_dir] + (["--threads", str(threads)] if threads else []) + list(sweep_args)
            log(f"gdsweep design: batch of {len(batch)} design(s), trials {batch[0][0].number}-{batch[-1][0].number}: "
                f"running {len(set(missing))} design(s) or preset(s) x {len(band_points(spec))} band runs")
            stop.child = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, preexec_fn=_child_setup)
            rc = stop.child.wait()
            stop.child = None
            rows = read_rows(sweep_dir)
            if rc != 0:
                code = {EXIT_STOPPED: EXIT_STOPPED, EXIT_BUSY: EXIT_BUSY, EXIT_BAD: EXIT_BAD, EXIT_IO: EXIT_IO}.get(rc, EXIT_FAILURE)
                if stop.stopped or rc == EXIT_STOPPED:
                    code = EXIT_STOPPED
                log(f"gdsweep design: `gdsweep sweep` exited with code {rc}; stopping (rerun the same command to resume)")
                break
            ran += len(set(missing))
            presets_missing = need([preset_name(p) for p in spec.presets])
        else:
            reused += len(batch)
        if not presets_counted and not presets_missing:  # the presets' runs count against cpu_s too
            presets_counted = True
            for p in spec.presets:
                cpu += _count_cpu(band_rows(rows, spec, preset_name(p)), counted_ids)
        for trial, name, values in batch:
            rs = band_rows(rows, spec, name)
            if any(r is None for r in rs):  # (the sweep completed, so this is an error of ours or of the store)
                log(f"gdsweep design: error: design {name} has runs missing from the store after its sweep")
                return EXIT_FAILURE, None
            res = evaluate(spec, rs)
            cpu += _count_cpu(rs, counted_ids)
            _tell(study, trial, spec, res)
            evaluated.append({"trial": trial.number, "name": name, "params": values, "result": res,
                              "band": band_table(spec, rs)})
    report = make_report(spec, rows, evaluated, cpu, time.monotonic() - t0, complete=(code == EXIT_OK),
                         reused=reused, ran=ran)
    write_outputs(out_dir, spec, report)
    if code == EXIT_STOPPED:
        log("gdsweep design: stopped; rerun the same command to resume (no stored run is evaluated again)")
    return code, report


def _count_cpu(rs, counted_ids):
    """CPU seconds of the rows not counted yet (_run_cpu_s)."""
    total = 0.0
    for r in rs:
        if r is not None and r["id"] not in counted_ids:
            counted_ids.add(r["id"])
            total += r.get("cpu_s", 0.0)
    return total


def make_report(spec, rows, evaluated, cpu, wall, complete, reused=0, ran=0):
    maximise = spec.direction == "max"
    better = (lambda a, b: a > b) if maximise else (lambda a, b: a < b)
    best = None
    best_unverified = None
    seen = set()
    unique = []
    for d in evaluated:
        if d["name"] in seen:
            continue
        seen.add(d["name"])
        unique.append(d)
    for d in unique:
        r = d["result"]
        if r["objective"] is None or not r["feasible"]:
            continue
        if r["verified"]:
            if best is None or better(r["objective"], best["result"]["objective"]):
                best = d
        elif best_unverified is None or better(r["objective"], best_unverified["result"]["objective"]):
            best_unverified = d
    presets = []
    for p in spec.presets:
        rs = band_rows(rows, spec, preset_name(p))
        if all(r is not None for r in rs):
            presets.append({"name": preset_name(p), "geometry": p, "result": evaluate(spec, rs), "band": band_table(spec, rs),
                            "run_paths": [r.get("run_path", "") for r in rs]})
    runs = sum(d["result"]["runs"] for d in unique)
    und = sum(d["result"]["undetermined"] + d["result"]["not_analysed"] for d in unique if d["result"]["status"] == "evaluated")
    warn = []
    if spec.no_chaotic and runs and und / runs > spec.max_undetermined:
        warn.append(f"the chaos verdict is undetermined (or missing) in {und} of {runs} design runs "
                    f"({100.0 * und / runs:.0f}% > max_undetermined_fraction {100.0 * spec.max_undetermined:.0f}%): "
                    + ("they were counted as chaotic, so feasible designs may have been missed"
                       if spec.undetermined == "infeasible" else
                       "designs resting on them are reported as unverified, not as feasible"))
    if best is None:
        warn.append("no feasible design was found within the budget")
    if best is not None:
        best = dict(best)
        best["run_paths"] = [rows_path(rows, spec, best["name"], a, f, sd) for a, f, sd in band_points(spec)]
    return {
        "format": "gdsweep-design", "format_version": 1, "name": spec.name, "complete": complete,
        "sampler": {"library": "optuna", "version": _optuna_version(), "sampler": spec.sampler, "seed": spec.seed,
                    "batch": spec.batch, "startup_trials": spec.startup},
        "params": [p.describe() for p in spec.params],
        "band": {spec.amp_key: spec.amps, "f": spec.freqs, "seeds": spec.seeds, "runs_per_design": len(band_points(spec))},
        "objective": {"quantity": spec.quantity, "reduce": spec.reduce, "direction": spec.direction},
        "constraints": {"no_chaotic": spec.no_chaotic, "undetermined": spec.undetermined,
                        "max_undetermined_fraction": spec.max_undetermined, "bounds": spec.bounds},
        "budget": {"evaluations": spec.evaluations, "cpu_s": spec.cpu_s},
        "evaluations": len(evaluated), "distinct_designs": len(unique),
        "designs_run_now": ran, "designs_from_store": reused,
        "cpu_s_runs": cpu, "wall_s_this_call": wall,
        "undetermined_runs": und, "design_runs": runs,
        "warnings": warn,
        "best": best, "best_unverified": best_unverified,
        "front": [d["name"] for d in pareto_front(unique, maximise)],
        "designs": evaluated, "presets": presets,
    }


def rows_path(rows, spec, name, a, f, sd):
    r = _row_for(rows, spec, name, a, f, sd)
    return r.get("run_path", "") if r else ""


def _optuna_version():
    try:
        import optuna
        return optuna.__version__
    except ImportError:
        return None


def write_outputs(out_dir, spec, report):
    _write_atomic(os.path.join(out_dir, "report.json"), json.dumps(report, indent=1, default=float) + "\n")
    _write_atomic(os.path.join(out_dir, "report.txt"), report_text(report))
    lines = ["trial,name," + ",".join(p.key for p in spec.params) + ",status,objective,margin,feasible,verified,chaotic,undetermined,runs,front"]
    front = set(report["front"])
    for d in report["designs"]:
        r = d["result"]
        vals = [d["params"][p.key] for p in spec.params]
        lines.append(",".join(str(x) for x in [d["trial"], d["name"]] + vals + [
            r["status"], "" if r["objective"] is None else repr(r["objective"]), "" if r["margin"] is None else repr(r["margin"]),
            int(bool(r["feasible"])), int(bool(r["verified"])), r["chaotic"], r["undetermined"] + r["not_analysed"], r["runs"],
            int(d["name"] in front)]))
    _write_atomic(os.path.join(out_dir, "designs.csv"), "\n".join(lines) + "\n")


def _fmt(x, nd=4):
    return "-" if x is None else f"{x:.{nd}g}"


def report_text(rep):
    q = rep["objective"]["quantity"]
    out = [f"design search {rep['name']}: {rep['evaluations']} evaluations ({rep['distinct_designs']} distinct designs), "
           f"{'complete' if rep['complete'] else 'INCOMPLETE (stopped; rerun to resume)'}",
           f"objective: {rep['objective']['reduce']} of {q} over the band, {rep['objective']['direction']}imised; "
           f"band {rep['band']}",
           f"constraints: no chaotic run = {rep['constraints']['no_chaotic']}, undetermined counts as "
           f"{rep['constraints']['undetermined']}; bounds {rep['constraints']['bounds']}",
           f"sampler: optuna {rep['sampler']['version']} {rep['sampler']['sampler']}, seed {rep['sampler']['seed']}",
           f"CPU: {rep['cpu_s_runs']:.0f} s of runs (their run files' provenance@cpu_time_s, presets included)"]
    for w in rep["warnings"]:
        out.append("WARNING: " + w)

    def block(title, d):
        r = d["result"]
        out.append(f"{title}: {d['name']} {d.get('params', '')}: {q} {_fmt(r['objective'])}, margin {_fmt(r['margin'])}, "
                   f"chaotic {r['chaotic']}, undetermined {r['undetermined'] + r['not_analysed']} of {r['runs']} runs")
        for c in d["band"]:
            amp = "U_r" if "U_r" in c else "U"
            out.append(f"    {amp} {c[amp]:g}, f {c['f']:g}: eta {_fmt(c.get('eta'))} +- {_fmt(c.get('eta_std'), 2)}, "
                       f"m/m_p {_fmt(c.get('mass_ratio'))} +- {_fmt(c.get('mass_ratio_std'), 2)}, "
                       f"A_G/g {_fmt(c.get('A_G_over_g'))}, verdicts {'/'.join(v or '-' for v in c['verdicts'])}")
    if rep["best"]:
        block("best feasible", rep["best"])
    if rep["best_unverified"]:
        block("best unverified (feasible only through undetermined verdicts)", rep["best_unverified"])
    for p in rep["presets"]:
        block("preset", p)
    out.append("front (objective against constraint margin): " + ", ".join(rep["front"]))
    return "\n".join(out) + "\n"


def open_design(path):
    """The report of a design search folder (DIR/report.json) as a dict."""
    p = os.path.join(os.fspath(path), "report.json") if os.path.isdir(path) else os.fspath(path)
    with open(p, encoding="utf-8") as fh:
        return json.load(fh)


def _plot(binary, out_dir, log):
    """The front and the cavities through `gdsweep plot design DIR` (an argument vector, no shell)."""
    try:
        r = subprocess.run([binary, "plot", "design", out_dir], stdin=subprocess.DEVNULL, capture_output=True, text=True)
    except OSError as e:
        log(f"gdsweep design: note: no figures ({e})")
        return
    if r.returncode != 0:
        log(f"gdsweep design: note: no figures (`gdsweep plot design` exited {r.returncode}: {r.stderr.strip()[-300:]})")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="gdsweep design", description="Design search over the plan's free scene keys "
                                 "(sweeps/README.md \"Design search\")")
    ap.add_argument("plan", help="a plan with a [design] section")
    ap.add_argument("-o", "--output", required=True, help="the search folder (its sweep in DIR/sweep)")
    ap.add_argument("--threads", type=int, default=None, help="threads of each batch's sweep (default: all cores)")
    ap.add_argument("--binary", default=None, help="the gdsweep binary (default: $GDSWEEP_BINARY, the build or install, PATH)")
    ap.add_argument("--no-plot", action="store_true", help="write no figures")
    ap.add_argument("--progress", default="lines", choices=["auto", "bar", "lines", "none"], help="the sweep's progress output")
    a = ap.parse_args(argv)

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    try:
        if a.threads is not None and a.threads < 1:
            raise DesignError("--threads", str(a.threads), "must be >= 1")
        try:
            with open(a.plan, "rb") as fh:
                text = fh.read().decode("utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise DesignError("plan", json.dumps(a.plan), f"cannot be read ({e})") from None
        spec = parse_plan(text, a.plan)
        try:
            import optuna  # noqa: F401
        except ImportError:
            raise DesignError("design", "(optuna)", "needs Optuna: apt-get install python3-optuna") from None
        binary = _find_binary(a.binary)
        if os.path.exists(a.output) and not os.path.isdir(a.output):
            raise DesignError("-o", json.dumps(a.output), "exists and is not a folder")
        validate_against_binary(spec, os.path.dirname(os.path.abspath(a.plan)), binary)
    except DesignError as e:
        print(f"gdsweep design: error: {e}", file=sys.stderr)
        return EXIT_BAD
    code, report = run_search(spec, a.plan, a.output, binary, a.threads, log, sweep_args=["--progress", a.progress])
    if report is not None:
        sys.stdout.write(report_text(report))
        if not a.no_plot:
            _plot(binary, a.output, log)
    return code


if __name__ == "__main__":
    sys.exit(main())
