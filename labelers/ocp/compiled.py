"""CasADi functions compiled to C once per machine and cached on disk.

CasADi's virtual machine evaluates a large SX function 3-5x slower than the same function
compiled with ``cc -O1``; the BoB's per-point Hessian block is such a function. The shared
library is cached under ``$BOBGYM_CACHE`` (default ``~/.cache/bobgym``), keyed by the hash of the
generated C code, so a changed model or formulation compiles afresh and concurrent processes
never read a half-written file. Without a working C compiler the function is returned as it is.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

FLAGS = ("-O1", "-shared", "-fPIC")


def cache_dir() -> Path:
    """Where compiled functions are kept."""
    return Path(os.environ.get("BOBGYM_CACHE", Path.home() / ".cache" / "bobgym")) / "casadi"


def compiled(fn: ca.Function) -> ca.Function:
    """``fn`` as a compiled external function (see the module docstring)."""
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        return fn
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{fn.name()}.c"
        gen = ca.CodeGenerator(src.name)
        gen.add(fn)
        gen.generate(f"{tmp}/")
        code = src.read_bytes()
        digest = hashlib.sha256(code + " ".join(FLAGS).encode()).hexdigest()[:16]
        lib = cache_dir() / f"{fn.name()}_{digest}.so"
        if not lib.exists():
            lib.parent.mkdir(parents=True, exist_ok=True)
            part = lib.with_suffix(f".{os.getpid()}.part")
            cmd = [cc, *FLAGS, str(src), "-o", str(part), "-lm"]
            done = subprocess.run(cmd, capture_output=True, text=True)
            if done.returncode != 0:
                warnings.warn(f"{cc} failed on {fn.name()}; evaluating it uncompiled", stacklevel=2)
                return fn
            os.replace(part, lib)  # atomic: a concurrent reader sees all of it or nothing
    return ca.external(fn.name(), str(lib))
