"""A closed loop's OSP configuration run through libcosim, the engine of DNV's Open Simulation
Platform, from Python (libcosimpy): dist/osp/<loop>/OspSystemStructure.xml as fmu-build ships
it, or one that `fmu-build hull` wrote for a hull of one's own (docs/using-osp.md).

libcosim's fixed-step algorithm: every simulator is stepped from t_k to t_k+1 (in parallel), then
every connected output is copied to its input (Jacobi); time is kept in integer nanoseconds.
Before the first step it runs Initialization Mode with one such exchange per simulator (three
here), so the controller starts from the target's and the plant's initial outputs and the
plant's first step gets the controller's forces of t_0. This is examples/uuv_loop.py's
master="jacobi" with clock="ns", call for call (tests/test_osp.py).

`run(config)` returns every Real output of every simulator after each step, keys
"<simulator>.<variable>", and "time": rows k = 1..N (libcosim's observers have no sample of
the initial values that libcosimpy returns: its sample reader drops the sample of step 0).

Usage: python examples/uuv_osp.py dist/osp/follow [--stop 300] [--log-level warning|trace]
           [--target NAME --plant NAME --x x --y y]   prints the UUV-submarine RMS over 100-300 s
"""

from __future__ import annotations

import pathlib
import sys
import xml.etree.ElementTree as ET

import numpy as np
from tqdm import tqdm

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from uuv_loop import grid_steps  # noqa: E402  (the grid's rule, the same in every master)

NS = {"osp": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
LOG_LEVELS = ("trace", "debug", "info", "warning", "error", "fatal")


class OspError(RuntimeError):
    """libcosim refused the configuration or a step."""


def grid(config) -> tuple[float, float]:
    """(BaseStepSize, EndTime) of a configuration (a directory or its OspSystemStructure.xml)."""
    path = pathlib.Path(config)
    if path.is_dir():
        path = path / "OspSystemStructure.xml"
    root = ET.parse(path).getroot()
    step = float(root.findtext("osp:BaseStepSize", namespaces=NS))
    end = root.findtext("osp:EndTime", namespaces=NS)
    return step, float(end) if end is not None else float("nan")


def run(config, stop_time: float | None = None, log_level: str = "warning", progress: bool = True) -> dict[str, np.ndarray]:
    """Runs `config` to `stop_time` (default: its EndTime) and returns the outputs after each step."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel[log_level.upper()])
    step, end = grid(config)
    stop_time = end if stop_time is None else stop_time
    n = grid_steps(stop_time, step)
    try:
        ex = CosimExecution.from_osp_config_file(str(config))
    except AssertionError as e:  # libcosimpy asserts on a NULL execution
        raise OspError(str(e)) from None
    obs = CosimObserver.create_time_series(buffer_size=n + 1)
    ex.add_observer(obs)
    outputs = []
    for info in ex.slave_infos():
        name = info.name.decode()
        for v in ex.slave_variables(info.index):
            if v.type == CosimVariableType.REAL.value and v.causality == CosimVariableCausality.OUTPUT.value:
                obs.start_time_series(info.index, v.reference, CosimVariableType.REAL)
                outputs.append((f"{name}.{v.name.decode()}", info.index, v.reference))
    # Chunks of at most 1 s of simulated time, for the progress bar.
    chunk = max(1, round(1.0 / step))
    with tqdm(total=n, desc=f"libcosim {pathlib.Path(config).name}", unit="step", disable=not progress, leave=False) as bar:
        done = 0
        while done < n:
            k = min(chunk, n - done)
            if not ex.step(k):
                raise OspError(f"libcosim: the step at t = {done * step:.6g} s failed: {ex.status()}")
            done += k
            bar.update(k)
    res = {}
    for key, index, ref in outputs:
        # From step 1: libcosimpy trims a reply by its zero step numbers, which would drop one more.
        times, steps, values = obs.time_series_real_samples(index, ref, 1, n + 1)
        if len(values) != n or list(steps[:1]) != [1] or steps[-1] != n:
            raise OspError(f"libcosim returned {len(values)} samples of {key} for {n} steps")
        res[key] = np.asarray(values, dtype=float)
        res.setdefault("time", np.asarray(times, dtype=float) / 1e9)
    return res


def rms_distance(res, target: str, plant: str, x: str = "x", y: str = "y", window=(100.0, 300.0)) -> float:
    """The UUV-submarine distance's RMS over `window`, as docs/results.md computes it."""
    t = res["time"]
    d = np.hypot(res[f"{plant}.{x}"] - res[f"{target}.x"], res[f"{plant}.{y}"] - res[f"{target}.y"])
    w = (t >= window[0]) & (t <= window[1])
    return float(np.sqrt(np.mean(d[w] ** 2)))


def main(argv=None) -> int:
    import argparse
    import time

    ap = argparse.ArgumentParser(description="Run an OSP configuration through libcosim and print the tracking RMS.")
    ap.add_argument("config", type=pathlib.Path, help="a directory with OspSystemStructure.xml, or the file")
    ap.add_argument("--stop", type=float, help="stop time (default: the configuration's EndTime)")
    ap.add_argument("--log-level", choices=LOG_LEVELS, default="warning")
    ap.add_argument("--target", default="MotherSubmarine", help="the target's simulator name")
    ap.add_argument("--plant", default="UuvPlant", help="the plant's simulator name")
    ap.add_argument("--x", default="x", help="the plant's north position output")
    ap.add_argument("--y", default="y", help="the plant's east position output")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        res = run(args.config, args.stop, args.log_level)
    except OspError as e:
        print(f"uuv_osp: {e}", file=sys.stderr)
        return 1
    except ValueError as e:
        ap.error(str(e))
    wall = time.perf_counter() - t0
    t = res["time"]
    d = np.hypot(res[f"{args.plant}.{args.x}"] - res[f"{args.target}.x"], res[f"{args.plant}.{args.y}"] - res[f"{args.target}.y"])
    print(f"{args.config}: {t[-1]:g} s in {wall:.1f} s wall time; final distance {d[-1]:.4f} m, "
          f"RMS distance 100-300 s {rms_distance(res, args.target, args.plant, args.x, args.y):.4f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
