"""The track stage's outputs (and the observation's, and the dataset's) are the same bytes
whichever BLAS kernels the CPU gets.

numpy's OpenBLAS picks its kernels per CPU (``OPENBLAS_CORETYPE`` forces one); kernels of
other vector widths add a product's terms in another order. The hand-centre model's fit and
its application once went through them (``@``, ``linalg.solve``) and the frames table
changed with the kernel. Here the real stages run, each core type in its own process, on a
short babbling (the hand-centre model fitted: a low ``centre_min_frames``, degree 2, the
tracker's noise on) and a short observation tracked with that model applied; every file they
write must be byte-identical across the core types (the metrics too, less their timings). The
fixed-order arithmetic that replaced BLAS rests on numpy's own sums, so one more run turns
numpy's SIMD dispatch off (``NPY_DISABLE_CPU_FEATURES``: every dispatched target).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

from pipeline.cli import main

ROOT = Path(__file__).resolve().parents[2]
# core type -> the CPU flag its kernels need (a CPU without it cannot run them); None: OpenBLAS's own choice
CORETYPES = {None: None, "Haswell": "avx2", "SkylakeX": "avx512f", "Sandybridge": "avx"}
OBSERVE = {"babble": {}, "observe": {"seed": 0, "agents": ["free_motion"], "free_motion": {"duration": 5.0}}}
TRACK = {"workers": 1, "point": "centre", "centre_min_frames": 10, "centre_degree": 2, "centre_holdout": 0.25,
         "centre_blocks": 2, "noise_px": 1.2, "centre_on_others": True}
TIMINGS = ("seconds", "frames_per_second")

# run in a fresh process per core type (OpenBLAS reads OPENBLAS_CORETYPE when it loads): print
# the kernels' name OpenBLAS reports and numpy's dispatched SIMD targets left on, then run the
# stages, with outputs relative to the cwd
DRIVER = r"""
import ctypes, glob, json, os, sys
import numpy
from numpy._core import _multiarray_umath as mu
from pipeline.cli import main

core = "unknown"
for lib in glob.glob(os.path.join(os.path.dirname(numpy.__file__) + ".libs", "*openblas*.so*")):
    for name in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename64_",
                 "openblas_get_corename"):
        f = getattr(ctypes.CDLL(lib), name, None)
        if f is not None:
            f.restype = ctypes.c_char_p
            core = f().decode()
            break
params, babbling, observation = sys.argv[1:4]
codes = [main(["track", "--params", params, "--input", babbling, "--frames", "frames.parquet", "--meta-dir", "meta",
               "--metrics", "tracking.json"]),
         main(["track", "--params", params, "--input", observation, "--frames", "free_motion.parquet",
               "--metrics", "tracking_free_motion.json", "--babbling-frames", "frames.parquet"]),
         main(["dataset", "--params", params, "--frames", "frames.parquet", "--out-dir", "dataset"])]
simd = [k for k in mu.__cpu_dispatch__ if mu.__cpu_features__.get(k)]
print("RESULT " + json.dumps({"core": core, "simd": simd, "codes": codes}))
"""


def cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    return next((set(line.split(":", 1)[1].split()) for line in text.splitlines() if line.startswith("flags")), set())


@pytest.fixture(scope="module")
def inputs(short_mcap, tmp_path_factory):
    """The params (the project's, with the track and dataset sections for a short capture) and
    a short observation of the free-moving hand."""
    d = tmp_path_factory.mktemp("blas")
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["track"].update(TRACK)
    params["dataset"].update({"blocks": 2, "gap": 2})
    (d / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    (d / "observe.yaml").write_text(yaml.safe_dump(OBSERVE))
    assert main(["observe", "--params", str(d / "observe.yaml"), "--out-dir", str(d / "raw"),
                 "--babbling", str(short_mcap)]) == 0
    return {"dir": d, "params": d / "params.yaml", "babbling": short_mcap, "observation": d / "raw" / "free_motion.mcap"}


def numpy_dispatch() -> list[str]:
    """numpy's dispatched SIMD targets on this CPU (what NPY_DISABLE_CPU_FEATURES can turn off)."""
    from numpy._core import _multiarray_umath as mu

    return [k for k in mu.__cpu_dispatch__ if mu.__cpu_features__.get(k)]


def run_stages(inputs: dict, core: str | None, no_simd: bool = False) -> Path:
    out = inputs["dir"] / f"out_{core or 'default'}{'_no_simd' if no_simd else ''}"
    out.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env["OPENBLAS_NUM_THREADS"] = "1"
    if core is not None:
        env["OPENBLAS_CORETYPE"] = core
    if no_simd:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(numpy_dispatch())
    proc = subprocess.run([sys.executable, "-c", DRIVER, str(inputs["params"]), str(inputs["babbling"]),
                           str(inputs["observation"])], cwd=out, env=env, capture_output=True, text=True, timeout=300)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stderr[-3000:]
    result = json.loads(lines[-1][len("RESULT "):])
    assert result["codes"] == [0, 0, 0], proc.stderr[-3000:]
    if core is not None:  # the kernels asked for are the ones that ran: else the test compares nothing
        assert result["core"] == core, f"OPENBLAS_CORETYPE={core} ran OpenBLAS's {result['core']} kernels"
    if no_simd:
        assert result["simd"] == [], f"NPY_DISABLE_CPU_FEATURES left numpy's {result['simd']} on"
    return out


def contents(out: Path) -> dict[str, bytes]:
    """Every file the stages wrote: the bytes; a metrics file's without its timings."""
    files = {}
    for path in sorted(p for p in out.rglob("*") if p.is_file()):
        data = path.read_bytes()
        if path.name.startswith("tracking"):
            m = json.loads(data)
            data = json.dumps({k: v for k, v in m.items() if k not in TIMINGS}, sort_keys=True).encode()
        files[str(path.relative_to(out))] = data
    return files


def test_stage_outputs_are_the_same_bytes_under_every_blas_kernel(inputs):
    flags = cpu_flags()
    cores = [c for c, flag in CORETYPES.items() if flag is None or flag in flags]
    if len(cores) < 3:
        pytest.skip(f"this CPU runs only {cores} of OpenBLAS's core types {list(CORETYPES)}")
    todo = {f"OPENBLAS_CORETYPE={core}" if core else "the default": (core, False) for core in cores}
    if numpy_dispatch():
        todo["the default with numpy's SIMD dispatch off"] = (None, True)
    with ThreadPoolExecutor(2) as pool:  # two processes at a time: the machine's two cores
        done = {name: pool.submit(run_stages, inputs, *how) for name, how in todo.items()}
        runs = {name: contents(job.result()) for name, job in done.items()}
    ref_name, ref = next(iter(runs.items()))
    assert {"frames.parquet", "meta/info.json", "meta/stats.json", "tracking.json", "free_motion.parquet",
            "tracking_free_motion.json", "dataset/train.parquet", "dataset/test.parquet",
            "dataset/normalisation.json"} <= set(ref)
    info = json.loads(ref["meta/info.json"])
    assert info["hand_centre_model"] is not None  # the fitted model is applied: what the kernels once changed
    assert json.loads(ref["tracking_free_motion.json"])["centre_model"]["applied"] is True
    for name, files in runs.items():
        assert set(files) == set(ref), f"{name} wrote other files than {ref_name}"
        differ = [f for f in ref if files[f] != ref[f]]
        assert not differ, f"{name} and {ref_name} wrote different {differ}"
