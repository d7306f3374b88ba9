"""The NLP's functions as compiled C, for solves that repeat (sweeps, benchmarks).

The cost, the constraint rows, the gradient of the cost, the constraint
Jacobian and the Hessian of the Lagrangian of a
:class:`~footfall.nlp.structure.Structure` are generated as C by CasADi and
built into a shared library with the machine's C compiler (``$CC``, else
``cc`` or ``gcc``), once per structure: the library is kept in footfall's
cache folder, named by a hash of its source, so later processes load it at
once. Evaluated as C they take a quarter of the time they take in CasADi's
virtual machine, which halves a walk's solve; building the library takes
seconds (numbers in lab/notebook.md), so it pays off from a few solves of the
same structure on.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from footfall.errors import SolverUnavailableError

#: optimization level of the build: -O2 builds several times slower for
#: little faster code on these functions (lab/notebook.md)
FLAGS = ("-O1", "-shared", "-fPIC")
#: the compiled functions: the cost f and the rows g each on its own, so that
#: IPOPT's call of one does not evaluate the other, and the derivatives
NAMES = ("f", "g", "grad_f", "jac_g", "hess_lag")
DERIVATIVES = NAMES[2:]


def compiler() -> str | None:
    """The C compiler to build with: $CC, else cc or gcc on the PATH (None: none)."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def functions(structure) -> dict:
    """{"f", "g", "grad_f", "jac_g", "hess_lag"}: the structure's cost, rows
    and derivative functions of (x, p), loaded from their compiled library
    (built first if it is not in the cache). Raises SolverUnavailableError
    without a working C compiler."""
    import casadi as ca

    if getattr(structure, "compiled", None) is None:
        cc = compiler()
        if cc is None:
            raise SolverUnavailableError(
                "the compiled NLP functions need a C compiler and none was found: install gcc "
                "(or set CC), or solve without --compiled"
            )
        funs = {
            "f": structure.f_fun,
            "g": structure.g_fun,
            **{name: getattr(structure, name) for name in DERIVATIVES},
        }
        gen = ca.CodeGenerator("footfall_nlp.c", {"with_header": False})
        for name in NAMES:
            gen.add(funs[name])
        source = gen.dump()
        digest = hashlib.sha256(
            "\0".join([source, ca.__version__, cc, *FLAGS]).encode()
        ).hexdigest()[:20]
        library = _built(source, digest, cc)
        structure.compiled = {name: ca.external(funs[name].name(), str(library)) for name in NAMES}
    return structure.compiled


def _built(source: str, digest: str, cc: str) -> Path:
    """The library of `source`: from the cache folder, else compiled into it
    (or into a temporary folder if the cache cannot be written)."""
    from footfall.nlp.model import cache_dir

    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        writable = os.access(folder, os.W_OK)
    except OSError:
        writable = False
    if not writable:
        folder = Path(tempfile.mkdtemp(prefix="footfall-nlp-"))
    library = folder / f"nlp-{digest}.so"
    if library.exists():
        return library
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        c_file = Path(tmp) / "footfall_nlp.c"
        c_file.write_text(source)
        out = Path(tmp) / library.name
        done = subprocess.run(
            [cc, *FLAGS, str(c_file), "-o", str(out)], capture_output=True, text=True
        )
        if done.returncode != 0:
            lines = [line for line in done.stderr.splitlines() if line.strip()]
            raise SolverUnavailableError(
                f"the C compiler {cc} failed on the NLP's derivatives "
                f"({lines[-1] if lines else f'exit code {done.returncode}'}); "
                "solve without --compiled"
            )
        os.replace(out, library)  # atomic: a concurrent build of the same source is identical
    return library
