"""The platform fingerprint (knifegrip.provenance): what an episode's bits depend on, in every report."""

import copy
import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

from knifegrip.provenance import ID_LENGTH, blas_architectures, fingerprint_id, platform_fingerprint


def test_the_fingerprint_names_the_blas_kernels_the_cpu_and_the_versions():
    import llvmlite
    import llvmlite.binding as llvm
    import mujoco
    import numba
    import scipy
    import threadpoolctl

    import knifegrip

    fp = platform_fingerprint()
    assert set(fp) == {"blas", "cpu", "versions", "machine", "system"}
    assert {"numpy", "scipy"} <= set(fp["blas"])  # the libraries bundled with each
    for lib in fp["blas"].values():
        assert set(lib) == {"internal_api", "version", "architecture", "library", "threading_layer"}
    loaded = {os.path.basename(i["filepath"]): i for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"}
    for lib in fp["blas"].values():
        assert lib["architecture"] == loaded[lib["library"]]["architecture"]
        assert lib["version"] == loaded[lib["library"]]["version"]
    assert fp["cpu"] == {"name": llvm.get_host_cpu_name(), "features": llvm.get_host_cpu_features().flatten(),
                         "numba_cpu_name": numba.config.CPU_NAME, "numba_cpu_features": numba.config.CPU_FEATURES}
    assert fp["versions"] == {"knifegrip": knifegrip.__version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
                              "scipy": scipy.__version__, "numba": numba.__version__,
                              "llvmlite": llvmlite.__version__, "python": platform.python_version()}
    assert (fp["machine"], fp["system"]) == (platform.machine(), platform.system())
    assert json.loads(json.dumps(fp)) == fp  # plain JSON data


def test_the_same_process_gives_the_same_id_and_another_fingerprint_another():
    fp = platform_fingerprint()
    pid = fingerprint_id(fp)
    assert len(pid) == ID_LENGTH and int(pid, 16) >= 0
    assert fingerprint_id(platform_fingerprint()) == pid == fingerprint_id(json.loads(json.dumps(fp)))
    other = copy.deepcopy(fp)
    other["blas"]["numpy"]["architecture"] = "no such kernel"
    assert fingerprint_id(other) != pid
    fp["versions"]["numpy"] = "0"  # a copy each call: the caller's edits stay its own
    assert platform_fingerprint()["versions"]["numpy"] == np.__version__


def test_other_openblas_kernels_give_another_fingerprint():
    """OPENBLAS_CORETYPE=Prescott forces OpenBLAS's oldest x86-64 kernels: the fingerprint says so."""
    here = platform_fingerprint()
    if platform.machine() != "x86_64" or here["blas"]["numpy"]["internal_api"] != "openblas":
        pytest.skip("needs x86-64 and OpenBLAS")
    code = ("import json; from knifegrip.provenance import blas_architectures, fingerprint_id, platform_fingerprint; "
            "fp = platform_fingerprint(); print(json.dumps([fingerprint_id(fp), blas_architectures(fp)]))")
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, "OPENBLAS_CORETYPE": "Prescott"},
                         capture_output=True, text=True, check=True).stdout
    other_id, families = json.loads(out)
    if families == blas_architectures(here):
        pytest.skip(f"this process runs the same kernels already ({families})")
    assert other_id != fingerprint_id(here)


def test_every_report_records_the_fingerprint_and_its_id():
    from knifegrip.episode import versions

    v = versions()
    assert v["platform_fingerprint"] == platform_fingerprint()
    assert v["platform_fingerprint_id"] == fingerprint_id(platform_fingerprint())
