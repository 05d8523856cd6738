"""The paper's closed loop through fmpy: MotherSubmarine -> UuvController -> UuvPlant.

Three FMI 2.0 co-simulation FMUs (dist/MotherSubmarine.fmu, dist/UuvController.fmu,
dist/UuvPlant.fmu), each an fmpy FMU2Slave, are stepped together on a fixed communication grid
t_k = start + k * step, k = 0..N (the time is computed, never accumulated). Scenarios are data
(examples/scenarios.json): start-value overrides by variable name for each FMU.

Master algorithm (also in docs/closed-loop.md):

Initialisation
  1. instantiate the three FMUs, setupExperiment(startTime), enterInitializationMode on all;
  2. set the scenario's parameter overrides (Real, Boolean, Integer by the declared type);
  3. read the submarine's outputs (x, y, psi) and the plant's outputs (x, y, psi, u, v, r),
     which both compute in Initialization Mode from their start values, and set all nine of
     the controller's inputs from them: the controller starts its virtual guidance point on the
     target's initial position and heading;
  4. exitInitializationMode on all three.

At each communication point t_k, k = 0..N
  1. read the submarine's outputs and the plant's outputs at t_k (neither has direct
     feed-through: they are states at t_k);
  2. set the controller's nine inputs x_r, y_r, psi_r, x, y, psi, u, v, r;
  3. read tau_u, tau_r and the diagnostics: the controller has direct feed-through from its
     inputs, so this tau is computed from the measurements at t_k (no lag);
  4. set the plant's inputs tau_u, tau_r;
  5. record row k;
  6. unless k = N, doStep all three from t_k to t_{k+1} (the order does not matter: every
     coupling value was exchanged in steps 1-4).

What is held: over [t_k, t_{k+1}) the plant integrates with tau_u, tau_r held at their t_k
values (zero-order hold; F_x, F_y, M_z stay 0) and the controller integrates its guidance,
RBF and filter states with its nine inputs held at their t_k values (inside the controller, by
default, the target position is moved on with the guidance's own velocity: target_hold = 1,
docs/uuv-controller.md). Nothing lags a step: row
k's tau is computed from row k's measurements and is the force applied over [t_k, t_{k+1}).

`run(..., master="jacobi")` exchanges after the steps instead (Jacobi): initialisation as above,
then over [t_k, t_{k+1}) each FMU holds the outputs read after the previous doStep (at k = 0 the
outputs read after initialisation), so the plant is driven by the tau the controller computed
at t_k from the measurements of t_{k-1}: its direct feed-through is not resolved, one step of
delay in the loop, the difference to the default is first order in the step.

`run(..., master="fmpy-ssp")` is the algorithm of fmpy's SSP simulator
(fmpy.ssp.simulation.simulate_ssp, fmpy 0.3.32), reproduced call for call so that
dist/UuvTracking.ssp can be checked against it (tests/test_ssp.py, docs/using-ssp.md): nothing is
exchanged in Initialization Mode (the controller starts from its zero inputs), every coupling
value is 0 over the first step, and then it is "jacobi". In both, row k is still the outputs
read at t_k (the controller's: with the inputs it held over the step to t_k).

Every FMI call is status-checked (fmpy raises on fmi2Discard, fmi2Error, fmi2Fatal) and every
value read is checked for NaN/inf; a failure stops the run with a `LoopError` naming the FMU, the
call, the time and the FMU's last log messages.

API (the tests and the NumPy reference rely on it): `Scenario`, `load_scenarios`, `run`,
`metrics`, `write_csv`, `plot`.

The same master runs the FMI 3.0 flavour: `run(..., dist="dist/fmi3")` (or `--dist dist/fmi3`)
loads dist/fmi3/*.fmu as fmpy FMU3Slaves (each unit follows its modelDescription's fmiVersion:
fmi3GetFloat64/SetFloat64/Int32/Boolean, fmi3EnterInitializationMode(startTime), fmi3DoStep),
the same calls in the same order (docs/fmi3.md).

`run(..., clock="ns")` keeps time as libcosim (OSP) does, in integer nanoseconds: t_k = k round(h
1e9) / 1e9 s, and each doStep's length is t_k+1 - t_k computed in double, which differ from the
default k h and h by an ulp at some k. With master="jacobi" and clock="ns" this is libcosim's
fixed-step algorithm call for call (tests/test_osp.py, docs/using-osp.md).

`run(..., plant=Hull(path, names))` puts a hull FMU of one's own in the plant's place
(docs/using-your-own-hull.md).

Usage: python examples/uuv_loop.py [SCENARIO] [--dist DIR] [--master feedthrough|jacobi|fmpy-ssp]
    [--clock float|ns] [--plant PATH --connect THEIRS=OURS ...]   (runs one scenario, prints metrics)
"""

from __future__ import annotations

import atexit
import collections
import ctypes
import dataclasses
import itertools
import json
import math
import pathlib
import shutil
import sys
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    defaultCallbacks,
    fmi2Boolean,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3Int32, fmi3ValueReference

REPO = pathlib.Path(__file__).resolve().parent.parent
DEFAULT_SCENARIOS = REPO / "examples" / "scenarios.json"
DEFAULT_DIST = REPO / "dist"

# Renaming of the submarine's outputs in the result.
TARGET_OUTPUTS = {"x": "x_r", "y": "y_r", "psi": "psi_r", "U": "U_r", "r": "r_r"}
PLANT_OUTPUTS = ["x", "y", "psi", "u", "v", "r", "tau_d1", "tau_d2", "tau_d3"]
HULL = ["m", "I_z", "X_udot", "Y_vdot", "N_rdot", "X_u", "X_uu", "Y_v", "Y_vv", "N_r", "N_rr"]
ROLES = ("target", "plant", "controller")

# A run's grid, as the Rust master has it (src/grid.rs): the most steps a run may have, and how
# close N step must be to the stop time, relative to the larger of the two.
MAX_STEPS = 10_000_000
GRID_TOLERANCE = 1e-9


def _number(x) -> str:
    """`x` as the Rust master writes a number in its messages (Rust's `{:?}`): Python's repr
    with the exponent's sign and leading zeros dropped, NaN and inf."""
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    mantissa, e, exponent = repr(x).partition("e")
    return f"{mantissa}e{int(exponent)}" if e else mantissa


def _seconds(x, what: str) -> float:
    """`x` as a float, or the grid's message for a value that is none."""
    try:
        return float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{what} {x!r} s: must be finite and positive") from None


def grid_steps(stop_time, step) -> int:
    """The number of steps N of the grid t_k = k step, k = 0..N, that ends at `stop_time`: the
    step and the stop time finite and positive, the stop time a whole multiple of the step (to
    GRID_TOLERANCE), N at most MAX_STEPS. Raises ValueError with the Rust master's message
    otherwise (uuv_fmi::grid::steps)."""
    h, stop = _seconds(step, "step"), _seconds(stop_time, "stop time")
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"step {_number(h)} s: must be finite and positive")
    if not (math.isfinite(stop) and stop > 0):
        raise ValueError(f"stop time {_number(stop)} s: must be finite and positive")
    ratio = stop / h
    n = round(ratio) if math.isfinite(ratio) else math.inf
    if not n <= MAX_STEPS:
        raise ValueError(f"stop time {_number(stop)} s at step {_number(h)} s: more than the {MAX_STEPS} steps a run may have")
    if not (n >= 1 and abs(n * h - stop) <= GRID_TOLERANCE * max(n * h, stop)):
        raise ValueError(f"stop time {_number(stop)} s: not a whole multiple of the step {_number(h)} s")
    return int(n)


class LoopError(RuntimeError):
    """The closed loop could not go on: which FMU, which call, at what time, and why."""


@dataclasses.dataclass
class Loop:
    """A closed loop as examples/scenarios.json declares it: the FMU of each role, which
    output feeds which input, and the start values the wiring implies."""

    name: str
    units: dict
    connections: list  # (source role, output, destination role, input)
    start: dict = dataclasses.field(default_factory=dict)
    description: str = ""

    @staticmethod
    def parse(name: str, spec: dict, path) -> "Loop":
        unknown = set(spec) - {"units", "connections", "start", "description"}
        if unknown:
            raise ValueError(f"{path}: loop {name!r} has unknown keys {sorted(unknown)}")
        if set(spec["units"]) != set(ROLES):
            raise ValueError(f"{path}: loop {name!r} must name the FMU of each role {ROLES}")
        connections = []
        for src, dst in spec["connections"]:
            (sr, so), (dr, di) = src.split(".", 1), dst.split(".", 1)
            if sr not in ROLES or dr not in ROLES:
                raise ValueError(f"{path}: loop {name!r}: {src} -> {dst} names a role that is not one of {ROLES}")
            connections.append((sr, so, dr, di))
        fed = [(dr, di) for _, _, dr, di in connections]
        if len(fed) != len(set(fed)):
            raise ValueError(f"{path}: loop {name!r} feeds an input twice")
        return Loop(name, dict(spec["units"]), connections, spec.get("start", {}), spec.get("description", ""))


@dataclasses.dataclass
class Scenario:
    """One closed-loop run: its loop, its grid and the start-value overrides of each role's
    FMU, by name."""

    name: str
    loop: Loop
    stop_time: float = 300.0
    step: float = 0.01
    target: dict = dataclasses.field(default_factory=dict)
    plant: dict = dataclasses.field(default_factory=dict)
    controller: dict = dataclasses.field(default_factory=dict)
    description: str = ""

    def start(self, role: str) -> dict:
        """The start values of a role: what the loop implies, then the scenario's overrides."""
        return {**self.loop.start.get(role, {}), **getattr(self, role)}


def load_loops(path=DEFAULT_SCENARIOS) -> dict[str, Loop]:
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    return {name: Loop.parse(name, spec, path) for name, spec in data["loops"].items()}


def load_scenarios(path=DEFAULT_SCENARIOS) -> dict[str, Scenario]:
    """The scenarios of a JSON file {"loops": {name: loop}, "scenarios": {name: {loop,
    stop_time, step, target, plant, controller, description}}}; keys starting with "_" are
    comments."""
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    loops = load_loops(path)
    allowed = {f.name for f in dataclasses.fields(Scenario)} - {"name"}
    scenarios = {}
    for name, spec in data["scenarios"].items():
        unknown = set(spec) - allowed
        if unknown:
            raise ValueError(f"{path}: scenario {name!r} has unknown keys {sorted(unknown)}")
        if spec.get("loop") not in loops:
            raise ValueError(f"{path}: scenario {name!r} names no loop of {sorted(loops)}")
        sc = Scenario(name=name, **{**spec, "loop": loops[spec["loop"]]})
        try:
            grid_steps(sc.stop_time, sc.step)
        except ValueError as e:
            raise ValueError(f"{path}: scenario {name!r}: {e}") from None
        scenarios[name] = sc
    return scenarios


# ---------------------------------------------------------------------------------------------
# FMUs


_EXTRACTED: dict = {}


def _cleanup_extracted():
    for _, unzipdir in _EXTRACTED.values():
        shutil.rmtree(unzipdir, ignore_errors=True)


atexit.register(_cleanup_extracted)


def _unpacked(fmu_path: pathlib.Path):
    """(model description, unzip directory) of an FMU, extracted once per process (again only if
    the file changed, e.g. rebuilt)."""
    if not fmu_path.is_file():
        raise LoopError(f"{fmu_path} is missing: run `cargo run --release -p fmu-build` first")
    st = fmu_path.stat()
    key = (str(fmu_path.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _EXTRACTED:
        unzipdir = extract(str(fmu_path), unzipdir=tempfile.mkdtemp(prefix=f"{fmu_path.stem}_"))
        _EXTRACTED[key] = (read_model_description(str(fmu_path)), unzipdir)
    return _EXTRACTED[key]


_LOGS: dict = {}  # instance name -> its last log messages


def _log_message(component, instance, status, category, message):
    name = instance.decode("utf-8", "replace") if instance else "?"
    text = message.decode("utf-8", "replace") if message else ""
    _LOGS.setdefault(name, collections.deque(maxlen=8)).append(text)
    if status == 1:  # fmi2Warning: worth seeing, but not an error
        print(f"[{name} warning] {text}", file=sys.stderr)


# One callback structure for every instance: fmpy's native proxy (which formats the printf
# arguments) keeps one Python logger per process, so the messages are told apart by the
# instance name the FMU passes.
_CALLBACKS = fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_log_message)
_CALLBACKS.allocateMemory = defaultCallbacks.allocateMemory
_CALLBACKS.freeMemory = defaultCallbacks.freeMemory
try:
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(_CALLBACKS))
except (ImportError, OSError, AttributeError):
    pass
_INSTANCES = itertools.count()


@dataclasses.dataclass
class Hull:
    """A plant FMU of one's own in place of UuvPlant: its path, and for each of its variables
    that the loop uses under UuvPlant's name (x, y, psi, u, v, r, tau_u, tau_r, ...) its own
    name (`names` maps ours to theirs; a name not in it is the same in both)."""

    path: pathlib.Path
    names: dict = dataclasses.field(default_factory=dict)

    @staticmethod
    def parse(path, connect: list[str]) -> "Hull":
        """From the command line: --plant PATH --connect theirs=ours ..., each split at its last
        "=" (UuvPlant's names never hold one, a hull's may), each name on either side once."""
        names = {}
        for pair in connect:
            theirs, sep, ours = pair.rpartition("=")
            if not sep or not theirs or not ours:
                raise ValueError(f"--connect {pair!r}: expected THEIRS=OURS (e.g. north=x)")
            if ours in names:
                raise ValueError(f"--connect {names[ours]}={ours} and --connect {pair}: two of the hull's variables for UuvPlant's {ours!r}")
            other = next((o for o, t in names.items() if t == theirs), None)
            if other is not None:
                raise ValueError(f"--connect {theirs}={other} and --connect {pair}: the hull's {theirs!r} for two of UuvPlant's variables")
            names[ours] = theirs
        return Hull(pathlib.Path(path), names)


class _Unit:
    """One FMU instance with fixed value-reference arrays, status-checked calls and its log.
    Variables are named as the loop names them; `names` maps those to the FMU's own."""

    def __init__(self, fmu_path: pathlib.Path, label: str, names: dict | None = None):
        self.label = label
        self.md, unzipdir = _unpacked(fmu_path)
        own = {v.name: v for v in self.md.modelVariables}
        self.names = dict(names or {})
        missing = [theirs for theirs in self.names.values() if theirs not in own]
        if missing:
            raise LoopError(f"{label} ({self.md.modelName}) has no variable(s) {missing} (--connect)")
        renamed = {theirs: ours for ours, theirs in self.names.items()}
        self.vars = {}
        for name, v in own.items():
            ours = renamed.get(name, name)
            if ours in self.vars:
                first = next(n for n in own if renamed.get(n, n) == ours)
                raise LoopError(f"{label} ({self.md.modelName}): its {first!r} and {name!r} would both be the loop's {ours!r} "
                                f"(a name left out of --connect stands for itself): map {ours!r} as well")
            self.vars[ours] = v
        self.instance_name = f"{label}#{next(_INSTANCES)}"
        self.log = _LOGS.setdefault(self.instance_name, collections.deque(maxlen=8))
        self.t = float("nan")
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        slave = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = slave(guid=self.md.guid, unzipDirectory=unzipdir,
                         modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.instance_name)
        # The value-reference, Real, Integer and Boolean types and the get/set of the version.
        if self.fmi3:
            self.c_vr, self.c_real, self.c_int, self.c_bool = fmi3ValueReference, fmi3Float64, fmi3Int32, fmi3Boolean
            self.get_real = self._sized(self.fmu.fmi3GetFloat64)
            self.set_real = self._sized(self.fmu.fmi3SetFloat64)
            self.set_int = self._sized(self.fmu.fmi3SetInt32)
            self.set_bool = self._sized(self.fmu.fmi3SetBoolean)
        else:
            self.c_vr, self.c_real, self.c_int, self.c_bool = fmi2ValueReference, fmi2Real, fmi2Integer, fmi2Boolean
            self.get_real, self.set_real = self.fmu.fmi2GetReal, self.fmu.fmi2SetReal
            self.set_int, self.set_bool = self.fmu.fmi2SetInteger, self.fmu.fmi2SetBoolean
        self.instantiated = False
        self.initialized = False

    @staticmethod
    def _sized(fn):
        """An FMI 3.0 get/set with the FMI 2.0 arguments: nValues = nValueReferences (scalars)."""
        return lambda comp, vr, n, buf: fn(comp, vr, n, buf, n)

    def do_step_function(self):
        """(function, component) of doStep(component, t, h, noSetFMUStatePriorToCurrentPoint)."""
        if not self.fmi3:
            return self.fmu.fmi2DoStep, self.fmu.component
        flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()]
        refs = [ctypes.byref(f) for f in flags]
        step = self.fmu.fmi3DoStep
        return (lambda comp, t, h, no_set: step(comp, t, h, no_set, *refs)), self.fmu.component

    def fail(self, what: str, why: str):
        log = "; ".join(self.log) if self.log else "(no log message)"
        raise LoopError(f"{self.label}: {what} at t = {self.t:.6g} s: {why.rstrip('.')}. FMU log: {log}")

    def call(self, what: str, fn, *args):
        try:
            return fn(*args)
        except FMICallException as e:
            self.fail(what, str(e))

    def has(self, name: str) -> bool:
        return name in self.vars

    def has_feedthrough(self) -> bool:
        """Does an output depend on an input within a communication point (ModelStructure;
        an output that declares nothing depends on every input)?"""
        return any(o.dependencies is None or any(d.causality == "input" for d in o.dependencies) for o in self.md.outputs)

    def vrs(self, names, causality=None):
        missing = [n for n in names if n not in self.vars]
        if missing:
            raise LoopError(f"{self.label} ({self.md.modelName}) has no variable(s) {missing}")
        if causality:
            wrong = [n for n in names if self.vars[n].causality != causality]
            if wrong:
                raise LoopError(f"{self.label}: {wrong} are not {causality}s")
        return [self.vars[n].valueReference for n in names]

    def reader(self, names):
        """A function returning the current values of `names` (Real) as a NumPy array."""
        n = len(names)
        vr = (self.c_vr * n)(*self.vrs(names))
        buf = (self.c_real * n)()
        view = np.frombuffer(buf, dtype=np.float64)
        get = self.get_real
        comp = self.fmu.component

        def read():
            self.call("fmi2GetReal", get, comp, vr, n, buf)
            if not np.all(np.isfinite(view)):
                bad = [names[i] for i in np.flatnonzero(~np.isfinite(view))]
                self.fail("fmi2GetReal", f"non-finite output {bad}")
            return view.copy()

        return read

    def writer(self, names):
        """A function setting the Reals `names` from a sequence of floats."""
        n = len(names)
        vr = (self.c_vr * n)(*self.vrs(names, causality="input"))
        buf = (self.c_real * n)()
        view = np.frombuffer(buf, dtype=np.float64)
        set_ = self.set_real
        comp = self.fmu.component

        def write(values):
            view[:] = values
            self.call("fmi2SetReal", set_, comp, vr, n, buf)

        return write

    def set_start_values(self, overrides: dict):
        for name, value in overrides.items():
            if name not in self.vars:
                raise LoopError(f"{self.label} ({self.md.modelName}) has no variable {name!r} (scenario override)")
            v = self.vars[name]
            vr = (self.c_vr * 1)(v.valueReference)
            if v.type == "Boolean":
                if not isinstance(value, bool):
                    raise LoopError(f"{self.label}.{name} is Boolean, the scenario gives {value!r}")
                self.call(f"fmi2SetBoolean({name})", self.set_bool, self.fmu.component, vr, 1,
                          (self.c_bool * 1)(value))
            elif v.type in ("Integer", "Enumeration", "Int32"):
                self.call(f"fmi2SetInteger({name})", self.set_int, self.fmu.component, vr, 1,
                          (self.c_int * 1)(int(value)))
            elif v.type in ("Real", "Float64"):
                self.call(f"fmi2SetReal({name})", self.set_real, self.fmu.component, vr, 1,
                          (self.c_real * 1)(float(value)))
            else:
                raise LoopError(f"{self.label}.{name}: cannot set a {v.type}")

    def start_value(self, name: str, overrides: dict) -> float:
        """The value a parameter has in the run: the scenario's override or the declared start."""
        if name in overrides:
            return float(overrides[name])
        start = self.vars[name].start
        if start is None:
            raise LoopError(f"{self.label}.{name} has no start value")
        return float(start == "true") if start in ("true", "false") else float(start)

    def instantiate(self, start_time: float):
        self.t = start_time
        try:
            if self.fmi3:
                # FMI 3.0's logger gets no instance name: one callback per unit.
                self.fmu.instantiate(logMessage=lambda env, status, cat, msg: _log_message(
                    None, self.instance_name.encode(), status, cat, msg))
            else:
                self.fmu.instantiate(callbacks=_CALLBACKS)
        except Exception as e:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
            self.fail("fmi2Instantiate", str(e))
        self.instantiated = True
        if self.fmi3:
            self.call("fmi3EnterInitializationMode", self.fmu.enterInitializationMode, None, start_time)
        else:
            self.call("fmi2SetupExperiment", self.fmu.setupExperiment, None, start_time)
            self.call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)

    def exit_initialization(self):
        self.call("fmi2ExitInitializationMode", self.fmu.exitInitializationMode)
        self.initialized = True

    def close(self):
        if self.initialized:
            try:
                self.fmu.terminate()
            except FMICallException:
                pass  # e.g. in the Error state, where only freeInstance is allowed
        if self.instantiated:
            self.fmu.freeInstance()
        self.instantiated = self.initialized = False
        _LOGS.pop(self.instance_name, None)


# ---------------------------------------------------------------------------------------------
# The master


MASTERS = ("feedthrough", "jacobi", "fmpy-ssp")
CLOCKS = ("float", "ns")


def run(scenario: Scenario, dist=DEFAULT_DIST, master: str = "feedthrough", plant: Hull | None = None,
        clock: str = "float") -> dict[str, np.ndarray]:
    """Runs `scenario` with `master` (one of MASTERS, see the module's docstring) and returns
    every signal at t_k = k step, k = 0..N (row 0: after initialisation). Keys: time; x_r, y_r, psi_r, U_r, r_r (submarine); x, y, psi, u, v, r,
    tau_d1..3 (plant, those it has); every controller output by its own name; f1, f2 (the actual
    uncertainty of eq. (33), computed from the recorded signals and the scenario's true and
    nominal parameters, see `uncertainty`, where the plant is UuvPlant). `plant` replaces the
    loop's plant by another hull FMU whose variables have other names (`Hull`). `clock` is how
    t_k and the step lengths are computed (one of CLOCKS, see the module's docstring)."""
    if master not in MASTERS:
        raise ValueError(f"unknown master {master!r} (one of {MASTERS})")
    if clock not in CLOCKS:
        raise ValueError(f"unknown clock {clock!r} (one of {CLOCKS})")
    dist = pathlib.Path(dist)
    loop = scenario.loop
    n_steps = grid_steps(scenario.stop_time, scenario.step)
    start, h = 0.0, float(scenario.step)
    if clock == "ns":
        h_ns = round(h * 1e9)
        if h_ns < 1:
            raise ValueError(f"step {_number(h)} s: below the 1 ns of clock 'ns'")

        def time_at(k):
            return (start * 1e9 + k * h_ns) / 1e9
    else:
        def time_at(k):
            return start + k * h

    def fmu_path(role):
        if role == "plant" and plant is not None:
            return plant.path
        return dist / f"{loop.units[role]}.fmu"

    names = {role: (plant.names if role == "plant" and plant is not None else {}) for role in ROLES}
    units = {role: _Unit(fmu_path(role), fmu_path(role).stem, names[role]) for role in ROLES}
    target, plant_unit, ctrl = units["target"], units["plant"], units["controller"]
    ctrl_outputs = [v.name for v in ctrl.md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]
    for name in ("tau_u", "tau_r"):
        if name not in ctrl_outputs:
            raise LoopError(f"{loop.units['controller']} has no output {name!r} (outputs: {ctrl_outputs})")
    ctrl_outputs = ["tau_u", "tau_r"] + [n for n in ctrl_outputs if n not in ("tau_u", "tau_r")]
    plant_outputs = [n for n in PLANT_OUTPUTS if plant_unit.has(n)]
    # What each role records (renamed for the result) beside what the loop connects.
    recorded = {"target": list(TARGET_OUTPUTS), "plant": plant_outputs, "controller": ctrl_outputs}
    sources = {role: list(dict.fromkeys(recorded[role] + [o for r, o, _, _ in loop.connections if r == role])) for role in ROLES}
    fed = {role: [(r, o, i) for r, o, d, i in loop.connections if d == role] for role in ROLES}
    # Roles whose outputs depend on their inputs within a point are read after their inputs are
    # set; the others (states at t_k) first, and their inputs set last.
    through = [role for role in ROLES if units[role].has_feedthrough()]
    states = [role for role in ROLES if role not in through]

    result_names = (["time"] + [TARGET_OUTPUTS[n] for n in recorded["target"]] + recorded["plant"] + recorded["controller"])
    rows = np.empty((n_steps + 1, len(result_names)))

    try:
        for role in ROLES:
            units[role].instantiate(start)
        for role in ROLES:
            units[role].set_start_values(scenario.start(role))
        read = {role: units[role].reader(sources[role]) for role in ROLES}
        write = {role: units[role].writer([i for _, _, i in fed[role]]) for role in ROLES if fed[role]}
        index = {role: {name: j for j, name in enumerate(sources[role])} for role in ROLES}
        out = {}

        def inputs_of(role, zero=False):
            return [0.0 if zero else out[r][index[r][o]] for r, o, _ in fed[role]]

        def exchange(first_step=False, initial=False):
            """One communication point of `master`: outputs read into `out`, inputs set."""
            if master == "feedthrough":
                for role in states:
                    out[role] = read[role]()
                for role in through:
                    if role in write:
                        write[role](inputs_of(role))
                    if not initial:
                        out[role] = read[role]()
                if not initial:
                    for role in states:
                        if role in write:
                            write[role](inputs_of(role))
            elif initial:
                # Jacobi: the feed-through units start from the outputs of initialisation;
                # fmpy's SSP master exchanges nothing in Initialization Mode.
                if master == "jacobi":
                    for role in states:
                        out[role] = read[role]()
                    for role in through:
                        if role in write:
                            write[role](inputs_of(role))
            else:
                for role in states:
                    out[role] = read[role]()
                for role in through:
                    out[role] = read[role]()
                for role in ROLES:
                    if role in write:
                        write[role](inputs_of(role, zero=first_step and master == "fmpy-ssp"))

        steps = [(units[role], *units[role].do_step_function()) for role in ROLES]

        exchange(initial=True)
        for role in ROLES:
            units[role].exit_initialization()

        for k in range(n_steps + 1):
            t = time_at(k)
            if master == "feedthrough" or k < n_steps:
                exchange(first_step=k == 0)
            else:
                for role in ROLES:
                    out[role] = read[role]()
            row = rows[k]
            row[0] = t
            j = 1
            for role in ROLES:
                n = len(recorded[role])
                row[j:j + n] = out[role][:n]
                j += n
            if k == n_steps:
                break
            h_k = time_at(k + 1) - t if clock == "ns" else h
            for unit, do_step, comp in steps:
                unit.t = t
                unit.call(f"fmi2DoStep({t:.6g}, {h_k})", do_step, comp, t, h_k, 1)
            for role in ROLES:
                units[role].t = time_at(k + 1)
    finally:
        for role in ROLES:
            units[role].close()

    res = {name: rows[:, j].copy() for j, name in enumerate(result_names)}
    if all(plant_unit.has(p) for p in HULL + ["scale", "tau_d1", "tau_d3"]) and {"u_d_dot", "r_d_dot"} <= set(res):
        scale = plant_unit.start_value("scale", scenario.start("plant"))
        truth = {p: scale * plant_unit.start_value(p, scenario.start("plant")) for p in HULL}
        nominal = {p: ctrl.start_value(p, scenario.start("controller")) for p in HULL}
        res["f1"], res["f2"] = uncertainty(res, truth, nominal)
    return res


def uncertainty(res, truth: dict, nominal: dict):
    """f1, f2 of eq. (33) along a run: the model error and disturbance that the RBF estimates
    f_hat_1, f_hat_2 should approximate (signs as in docs/paper-reconstruction.md, section 7, so
    that m11 u_e' = -x_e - k6 u_e + f_hat_1 - f1):

        f1 = -(m11^0 - m11) u_d' + (m22^0 - m22) v r - (d11^0 - d11) u - tau_d1
        f2 = -(m33^0 - m33) r_d' + (m11^0 - m22^0 - m11 + m22) u v - (d33^0 - d33) r - tau_d3

    `truth` is the plant's hull parameters (already times `scale`), `nominal` the controller's;
    the d_ii are evaluated at the recorded |u|, |r|, u_d' and r_d' are the controller's."""

    def diag(p):
        return p["m"] - p["X_udot"], p["m"] - p["Y_vdot"], p["I_z"] - p["N_rdot"]

    m11, m22, m33 = diag(truth)
    n11, n22, n33 = diag(nominal)
    u, v, r = res["u"], res["v"], res["r"]
    d11 = truth["X_u"] + truth["X_uu"] * np.abs(u)
    d33 = truth["N_r"] + truth["N_rr"] * np.abs(r)
    e11 = nominal["X_u"] + nominal["X_uu"] * np.abs(u)
    e33 = nominal["N_r"] + nominal["N_rr"] * np.abs(r)
    f1 = -(n11 - m11) * res["u_d_dot"] + (n22 - m22) * v * r - (e11 - d11) * u - res["tau_d1"]
    f2 = -(n33 - m33) * res["r_d_dot"] + (n11 - n22 - m11 + m22) * u * v - (e33 - d33) * r - res["tau_d3"]
    return f1, f2


# ---------------------------------------------------------------------------------------------
# Metrics, CSV, figures


def distances(res):
    """UUV-submarine, UUV-guidance and guidance-submarine distances (m)."""
    return (np.hypot(res["x"] - res["x_r"], res["y"] - res["y_r"]),
            np.hypot(res["x"] - res["x_v"], res["y"] - res["y_v"]),
            np.hypot(res["x_v"] - res["x_r"], res["y_v"] - res["y_r"]))


def settling_time(t, d, tol):
    """The time after which d stays <= tol to the end of the run; None if it ends above tol."""
    above = np.flatnonzero(d > tol)
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(d) - 1:
        return None
    return float(t[above[-1] + 1])


def _rms(x):
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def metrics(res) -> dict:
    """The table of docs/results.md for one run (distances in m, forces in N, N.m, times in s;
    a settling time is None when the distance ends above the bound). RMS windows: 100-300 s;
    "after 20 s": t >= 20 s. dv and dg (to the virtual point) only for a controller that has one."""
    t = res["time"]
    # The guidance distances where the controller has a virtual point (UuvController's x_v, y_v).
    pairs = zip(("d", "dv", "dg"), distances(res)) if "x_v" in res else [("d", np.hypot(res["x"] - res["x_r"], res["y"] - res["y_r"]))]
    d_r = np.hypot(res["x"] - res["x_r"], res["y"] - res["y_r"])
    win = (t >= 100.0) & (t <= 300.0)
    late = t >= 20.0
    out = {}
    for key, d in pairs:
        out[f"{key}_final"] = float(d[-1])
        out[f"{key}_max"] = float(d.max())
        out[f"{key}_max_100_300"] = float(d[win].max()) if np.any(win) else float("nan")
        out[f"{key}_rms_100_300"] = _rms(d[win])
    out["t_within_1m"] = settling_time(t, d_r, 1.0)
    out["t_within_2m"] = settling_time(t, d_r, 2.0)
    for name in ("tau_u", "tau_r"):
        out[f"{name}_min"], out[f"{name}_max"] = float(res[name].min()), float(res[name].max())
        lt = res[name][late]
        out[f"{name}_min_after_20"] = float(lt.min()) if lt.size else float("nan")
        out[f"{name}_max_after_20"] = float(lt.max()) if lt.size else float("nan")
    u, v = res["u"][late], res["v"][late]
    speed = np.hypot(u, v)
    out["backwards_fraction_after_20"] = float(np.mean(u < 0)) if u.size else float("nan")
    # cos of the angle between the bow (psi) and the velocity's direction psi + atan2(v, u):
    # +1 bow first, -1 stern first.
    out["mean_cos_heading_velocity_after_20"] = (
        float(np.mean(u[speed > 0] / speed[speed > 0])) if np.any(speed > 0) else float("nan"))
    return out


def write_csv(res, path):
    """Every signal of a run, one column each, one row per communication point."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(res)
    # A name with a comma, a quote or a line break quoted as RFC 4180 has it (the Rust master's too).
    header = ",".join(f'"{n.replace(chr(34), 2 * chr(34))}"' if any(c in n for c in ',"\r\n') else n for n in names)
    np.savetxt(path, np.column_stack([res[n] for n in names]), delimiter=",", header=header,
               comments="", fmt="%.10g")


def plot(res, outdir, name) -> list[pathlib.Path]:
    """Five PNGs in `outdir`: <name>_trajectory, _errors, _velocities, _rbf, _controls."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    t = res["time"]
    d_r, d_v, d_g = distances(res)
    files = []

    def save(fig, suffix):
        fig.tight_layout()
        path = outdir / f"{name}_{suffix}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)

    # x north (up), y east (right), as in the paper's Figure 4.
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    ax.plot(res["y_r"], res["x_r"], "k-", lw=2.2, label="mother submarine")
    ax.plot(res["y_v"], res["x_v"], "g--", lw=1.4, label="virtual guidance (x_v, y_v)")
    ax.plot(res["y"], res["x"], "r-", lw=1.0, label="UUV")
    ax.plot(res["y"][0], res["x"][0], "ro")
    ax.plot(res["y_r"][0], res["x_r"][0], "ks")
    ax.set_xlabel("y (m, east)")
    ax.set_ylabel("x (m, north)")
    ax.set_title(f"{name}: trajectories in the x-y plane")
    ax.axis("equal")
    ax.grid(True)
    ax.legend(loc="best")
    save(fig, "trajectory")

    fig, axs = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    axs[0].plot(t, res["x_e"], label="x_e (m)")
    axs[0].plot(t, res["y_e"], label="y_e (m)")
    axs[0].plot(t, np.unwrap(res["psi_e"]), label="psi_e (rad, unwrapped; +-pi: stern first)")
    axs[0].set_title(f"{name}: tracking errors w.r.t. the virtual point, eq. (12)")
    axs[0].grid(True)
    axs[0].legend(loc="best")
    floor = 1e-3  # the guidance starts on the submarine: d_g(0) = 0 would stretch the log axis
    axs[1].semilogy(t, np.maximum(d_r, floor), "r", label="UUV - submarine")
    axs[1].semilogy(t, np.maximum(d_v, floor), "b", label="UUV - guidance")
    axs[1].semilogy(t, np.maximum(d_g, floor), "g--", label="guidance - submarine")
    axs[1].set_ylabel("distance (m)")
    axs[1].set_xlabel("t (s)")
    axs[1].grid(True, which="both")
    axs[1].legend(loc="best")
    save(fig, "errors")

    fig, axs = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for ax, key, unit in zip(axs, ("u", "v", "r"), ("m/s", "m/s", "rad/s")):
        ax.plot(t, res[key], label=key)
        ax.set_ylabel(f"{key} ({unit})")
        ax.grid(True)
    axs[0].plot(t, res["u_d"], "--", lw=0.9, label="u_d")
    axs[0].plot(t, res["U_r"], ":", lw=1.2, label="submarine speed U (diagnostic)")
    axs[0].legend(loc="best")
    axs[2].plot(t, res["r_d"], "--", lw=0.9, label="r_d")
    axs[2].legend(loc="best")
    axs[0].set_title(f"{name}: surge, sway and yaw velocities")
    axs[2].set_xlabel("t (s)")
    save(fig, "velocities")

    fig, axs = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for ax, i, unit in zip(axs, (1, 2), ("N", "N.m")):
        ax.plot(t, res[f"f{i}"], "k", lw=1.0, label=f"f{i}, actual (eq. 33)")
        ax.plot(t, res[f"f_hat_{i}"], "r--", lw=1.0, label=f"f_hat_{i}, RBF estimate")
        ax.set_ylabel(f"f{i} ({unit})")
        ax.grid(True)
        ax.legend(loc="best")
        _clip_to_late(ax, t, [res[f"f{i}"], res[f"f_hat_{i}"]])
    axs[0].set_title(f"{name}: uncertainty and its RBF estimate (y range fitted to t >= 5 s)")
    axs[1].set_xlabel("t (s)")
    save(fig, "rbf")

    # Left: the whole run; right: after 20 s, when the start transient is over.
    fig, axs = plt.subplots(2, 2, figsize=(11, 6.5), sharex="col")
    late = t >= 20.0
    for row, (key, unit) in enumerate((("tau_u", "N"), ("tau_r", "N.m"))):
        axs[row, 0].plot(t, res[key], lw=0.9)
        axs[row, 1].plot(t[late], res[key][late], lw=0.9)
        axs[row, 0].set_ylabel(f"{key} ({unit})")
        for ax in axs[row]:
            ax.grid(True)
    axs[0, 0].set_title(f"{name}: control actions, 0-{t[-1]:g} s")
    axs[0, 1].set_title("after 20 s")
    axs[1, 0].set_xlabel("t (s)")
    axs[1, 1].set_xlabel("t (s)")
    save(fig, "controls")
    return files


def _clip_to_late(ax, t, series, after=5.0):
    """Fit the y axis to t >= after, so that a start transient does not flatten the rest."""
    late = t >= after
    if not np.any(late):
        return
    lo = min(float(np.min(s[late])) for s in series)
    hi = max(float(np.max(s[late])) for s in series)
    pad = 0.08 * (hi - lo) if hi > lo else 1.0
    ax.set_ylim(lo - pad, hi + pad)


def main(argv=None) -> int:
    import argparse
    import time

    ap = argparse.ArgumentParser(description="Run one closed-loop scenario through fmpy and print its metrics.")
    ap.add_argument("scenario", nargs="?", default="smoke")
    ap.add_argument("--dist", type=pathlib.Path, default=DEFAULT_DIST)
    ap.add_argument("--scenarios", type=pathlib.Path, default=DEFAULT_SCENARIOS)
    ap.add_argument("--master", choices=MASTERS, default="feedthrough",
                    help="feedthrough (default: the controller's direct feed-through resolved at each point), "
                         "jacobi (exchange after the steps, as libcosim), fmpy-ssp (fmpy's SSP simulator)")
    ap.add_argument("--clock", choices=CLOCKS, default="float",
                    help="float: t_k = k h; ns: libcosim's integer nanoseconds")
    ap.add_argument("--plant", type=pathlib.Path, help="a hull FMU of one's own in UuvPlant's place")
    ap.add_argument("--connect", action="append", default=[], metavar="THEIRS=OURS",
                    help="one of --plant's variables that the loop knows as UuvPlant's OURS (repeat)")
    ap.add_argument("--csv", type=pathlib.Path, help="write every signal to this CSV file")
    args = ap.parse_args(argv)
    if args.connect and args.plant is None:
        ap.error("--connect names the variables of a --plant of one's own")
    try:
        scenarios = load_scenarios(args.scenarios)
        if args.scenario not in scenarios:
            ap.error(f"{args.scenarios} has no scenario {args.scenario!r}")
        sc = scenarios[args.scenario]
        hull = Hull.parse(args.plant, args.connect) if args.plant is not None else None
        grid_steps(sc.stop_time, sc.step)
    except ValueError as e:
        ap.error(str(e))
    t0 = time.perf_counter()
    try:
        res = run(sc, args.dist, master=args.master, plant=hull, clock=args.clock)
    except (LoopError, ValueError) as e:
        print(f"uuv_loop: {e}", file=sys.stderr)
        return 1
    if args.csv:
        write_csv(res, args.csv)
    print(f"{sc.name}: {sc.stop_time} s in {time.perf_counter() - t0:.1f} s wall time ({args.master} master)")
    for key, value in metrics(res).items():
        print(f"  {key:40s} {value if value is None else f'{value:.4g}'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
