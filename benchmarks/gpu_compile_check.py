"""Compile the GPU backend's kernels for a real card, without one: do their typing and code
generation hold beyond Numba's CUDA simulator (which runs them as Python)?

Run with ``pip install -e ".[gpu]"`` (numba-cuda and the CUDA toolkit wheels; no GPU or driver
needed)::

    python benchmarks/gpu_compile_check.py [--cc 9.0]

A subprocess runs two steps of a tiny batch in the simulator and keeps the kernels' arguments;
this process then types both kernels on them, compiles them to PTX for compute capability
``--cc`` and, where ``ptxas`` is found (the toolkit wheels ship it), assembles the PTX and prints
its resource report (registers, spills). Without numba-cuda's compiler it says so and exits.
It measures nothing about speed.
"""

from __future__ import annotations

import argparse
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CAPTURE = textwrap.dedent("""
    import dataclasses, pickle, sys
    sys.path.insert(0, sys.argv[2])
    import shared_case
    from pantocat.dynamics import gpu
    from pantocat.dynamics.simulate import prepare
    from pantocat.system.shared import prepare_shared
    case = shared_case.case(**{"catenary.spans.0.repeat": 2, "run.element_length": 2.0,
                               "run.end_position": 62.5, "statistics.section": [60.0, 62.5]})
    shared = prepare_shared(case)
    runs = [dataclasses.replace(prepare(case, shared=shared), n_steps=2) for _ in range(2)]
    captured = {}

    class Capture:
        def __init__(self, name, kernel):
            self.name, self.kernel = name, kernel

        def __getitem__(self, config):
            def launch(*args):
                captured[self.name] = [a.copy_to_host() if hasattr(a, "copy_to_host") else a
                                       for a in args]
                return self.kernel[config](*args)
            return launch

    gpu._step_kernel = Capture("_step_kernel", gpu._step_kernel)
    gpu._record_kernel = Capture("_record_kernel", gpu._record_kernel)
    stepper = gpu.GpuEnsemble()
    stepper.run(runs)
    captured["lanes"] = stepper.lanes
    with open(sys.argv[1], "wb") as f:
        pickle.dump(captured, f)
""")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cc", default="9.0", help="compute capability (default 9.0, H100)")
    args = parser.parse_args()
    cc = tuple(int(x) for x in args.cc.split("."))
    try:
        import numba_cuda  # the maintained CUDA target, with its compiler
    except ImportError:
        print("numba-cuda is not installed (pip install -e \".[gpu]\"); nothing checked")
        return 0
    if os.environ.get("NUMBA_ENABLE_CUDASIM") == "1":
        print("unset NUMBA_ENABLE_CUDASIM: this process compiles for the real target")
        return 0
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "args.pkl"
        env = {**os.environ, "NUMBA_ENABLE_CUDASIM": "1"}
        done = subprocess.run([sys.executable, "-c", CAPTURE, str(path), str(ROOT / "tests")],
                              env=env, capture_output=True, text=True, check=False, cwd=ROOT)
        if done.returncode != 0:
            print(done.stderr[-3000:])
            return 1
        with open(path, "rb") as f:
            captured = pickle.load(f)

        import numba
        import numba.cuda.compiler as compiler
        import numba.cuda.dispatcher as dispatcher
        from numba import cuda, types

        class Device:  # the compute capability asked for, with no device to ask
            compute_capability = cc

        dispatcher.get_current_device = lambda: Device()  # type: ignore[attr-defined]
        compiler.get_current_device = lambda: Device()  # type: ignore[attr-defined]
        from pantocat.dynamics import gpu

        ptxas = shutil.which("ptxas") or next(
            (str(p) for p in Path(sys.prefix).rglob("ptxas") if p.is_file()), None)
        print(f"numba-cuda {numba_cuda.__version__ if hasattr(numba_cuda, '__version__') else '?'}"
              f", numba {numba.__version__}, sm_{cc[0]}{cc[1]}; the captured batch ran with "
              f"{captured['lanes']} lane(s) per run")
        for name in ("_record_kernel", "_step_kernel"):
            kernel = getattr(gpu, name)
            signature = tuple(types.int64 if isinstance(a, int) else numba.typeof(a)
                              for a in captured[name])
            try:
                ptx, _ = cuda.compile_ptx(kernel.py_func, signature, cc=cc)
            except Exception as exc:  # the point of the check: say what fails
                print(f"{name}: does not compile: {type(exc).__name__}: {exc}")
                return 1
            print(f"{name}: PTX of {ptx.count(chr(10))} lines")
            if ptxas is None:
                continue
            source = Path(scratch) / f"{name}.ptx"
            source.write_text(ptx, encoding="utf-8")
            report = subprocess.run([ptxas, f"-arch=sm_{cc[0]}{cc[1]}", "-v", str(source),
                                     "-o", str(source.with_suffix(".cubin"))],
                                    capture_output=True, text=True, check=False)
            lines = [line.strip() for line in report.stderr.splitlines()
                     if "registers" in line or "spill" in line or "error" in line]
            print(f"  ptxas: {'; '.join(lines) or report.stderr.strip()[-500:]}")
            if report.returncode != 0:
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
