"""Toolchain discovery, the per-user build cache and the two build steps.

Two builds, both cached under :func:`cache_dir`:

1. the **generator** (``generator.cpp`` compiled against Pinocchio's and
   CasADi's headers from the ``pin`` and ``casadi`` wheels, linked to the
   wheel's ``libcasadi``): one per toolchain, one to a few minutes;
2. the **model build**: the generator run on a model specification
   (:mod:`bike_pin.compiled.spec`) writes C and serialized CasADi Functions;
   the C and ``wrapper.c`` are compiled (in parallel) into a CPython
   extension.  One per model *structure* (rider or not, zero pattern), tens
   of seconds; a new parameter set of the same structure builds nothing.

Each build directory is keyed by a SHA-256 of everything that changes its
result (sources, specification, ``pin``/``casadi``/Python versions, compiler
path, version and flags).  A build runs in a private temporary directory
under an exclusive file lock (``fcntl.flock`` on ``<dir>.lock``) and is
published by an atomic ``os.rename``: concurrent processes wait for the
first one and reuse its result, a crash leaves no half-written build.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import BikePinError

try:
    import fcntl
except ImportError:  # not POSIX: no build (the numpy backend is used)
    fcntl = None

#: Environment variable: the cache directory (default ``~/.cache/bike_pin``).
CACHE_ENV = "BIKE_PIN_CACHE_DIR"
#: Environment variable: the C++ compiler (default ``$CXX``, else ``c++``).
CXX_ENV = "BIKE_PIN_CXX"
#: Macros Pinocchio's variant of joint types needs (more than Boost.MPL's default 20 types).
PINOCCHIO_DEFINES = ("-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                     "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12")
#: Optimization of the generator: it runs once per structure, -O1 halves its compile time.
GENERATOR_FLAGS = ("-std=c++17", "-O1")
#: Optimization of the generated code (the hot path).
GENERATED_FLAGS = ("-O2", "-fPIC", "-fno-math-errno")
#: Format version of a build directory (bump when the layout changes).
BUILD_FORMAT = 1


class BuildError(BikePinError):
    """The compiled backend cannot be built (compiler error, missing headers): an environment error."""


class CompilerNotFoundError(BuildError):
    """No C/C++ compiler: the numpy backend is used."""


@dataclass(frozen=True)
class Toolchain:
    """Compiler and the header/library locations of the installed wheels."""

    cxx: str
    cxx_version: str
    include_dirs: tuple
    casadi_lib_dir: str
    python_include: str
    ext_suffix: str
    versions: dict

    def fingerprint(self) -> str:
        """Text that changes whenever a build with this toolchain would."""
        return json.dumps(dict(cxx=self.cxx, cxx_version=self.cxx_version, versions=self.versions,
                               ext_suffix=self.ext_suffix, format=BUILD_FORMAT), sort_keys=True)


_TOOLCHAINS: dict[str, Toolchain] = {}


def cache_dir() -> Path:
    """The build cache: ``$BIKE_PIN_CACHE_DIR``, else ``$XDG_CACHE_HOME/bike_pin``, else ``~/.cache/bike_pin``."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "bike_pin"


def _find_up(start: str, rel: str) -> Path | None:
    p = Path(start).resolve()
    for d in [p, *p.parents]:
        if (d / rel).exists():
            return d
    return None


def toolchain() -> Toolchain:
    """The compiler and the wheel headers, found once per process and compiler name.

    Raises
    ------
    CompilerNotFoundError
        If the compiler named by ``$BIKE_PIN_CXX`` / ``$CXX`` / ``c++`` is missing.
    BuildError
        If the Pinocchio, CasADi or Python headers are missing.
    """
    name = os.environ.get(CXX_ENV) or os.environ.get("CXX") or "c++"
    if name in _TOOLCHAINS:
        return _TOOLCHAINS[name]
    path = shutil.which(name)
    if path is None:
        raise CompilerNotFoundError(f"no C++ compiler {name!r} found (set ${CXX_ENV} or $CXX)")
    try:
        out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        raise CompilerNotFoundError(f"C++ compiler {path!r} does not run: {exc}") from None
    if out.returncode != 0:
        raise CompilerNotFoundError(f"C++ compiler {path!r} does not run: {out.stderr.strip()[:200]}")
    import pinocchio

    casadi_dir, casadi_version = casadi_location()
    pin_root = _find_up(pinocchio.__file__, "include/pinocchio/autodiff/casadi.hpp")
    if pin_root is None:
        raise BuildError("Pinocchio's C++ headers (pinocchio/autodiff/casadi.hpp) are not installed "
                         "with the 'pin' package")
    if not (casadi_dir / "include" / "casadi" / "casadi.hpp").exists():
        raise BuildError(f"CasADi's C++ headers are missing from {casadi_dir}")
    py_inc = sysconfig.get_paths()["include"]
    if not os.path.exists(os.path.join(py_inc, "Python.h")):
        raise BuildError(f"Python.h not found in {py_inc} (install the Python development headers)")
    inc = (str(pin_root / "include"), str(casadi_dir / "include"), str(casadi_dir / "include" / "eigen3"))
    tc = Toolchain(cxx=path, cxx_version=out.stdout.splitlines()[0] if out.stdout else "",
                   include_dirs=inc, casadi_lib_dir=str(casadi_dir), python_include=py_inc,
                   ext_suffix=sysconfig.get_config_var("EXT_SUFFIX") or ".so",
                   versions=dict(pin=pinocchio.__version__, casadi=casadi_version,
                                 python=sys.version.split()[0]))
    _TOOLCHAINS[name] = tc
    return tc


def casadi_location() -> tuple[Path, str]:
    """CasADi's package directory and version, found without importing it.

    A run that loads its builds never needs CasADi itself, whose import costs a few tenths of a second.
    The version is the ``Version:`` field of the ``METADATA`` of the one ``casadi-*.dist-info``
    directory beside the package, what :func:`importlib.metadata.version` returns, read without
    importing :mod:`importlib.metadata` (tens of milliseconds, more than the rest of the toolchain's
    look-up); with none or several there, that function is asked.
    """
    import importlib.util

    try:
        spec = importlib.util.find_spec("casadi")
        locations = list(spec.submodule_search_locations or []) if spec is not None else []
    except (ImportError, ValueError):
        locations = []
    if locations:
        where = Path(locations[0]).resolve()
        infos = list(where.parent.glob("casadi-*.dist-info"))
        version = _metadata_version(infos[0] / "METADATA") if len(infos) == 1 else None
        if version:
            return where, version
        import importlib.metadata

        try:
            return where, importlib.metadata.version("casadi")
        except importlib.metadata.PackageNotFoundError:
            pass
    import casadi  # not a regular installed package: ask the module itself

    return Path(casadi.__file__).resolve().parent, casadi.__version__


def _metadata_version(path: Path) -> str | None:
    """The ``Version:`` field of a distribution's ``METADATA`` file (its header), or None."""
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                if not line.strip():  # the end of the header
                    break
                if line.startswith("Version:"):
                    return line[len("Version:"):].strip() or None
    except (OSError, UnicodeDecodeError):
        pass
    return None


def _source(name: str) -> bytes:
    return resources.files("bike_pin.compiled").joinpath(name).read_bytes()


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(p if isinstance(p, bytes) else str(p).encode())
        h.update(b"\0")
    return h.hexdigest()


def _failed(what: str, cmd: list[str], returncode: int, output: str) -> BuildError:
    """A one-line BuildError; the command and the compiler's output go to a log file in the cache."""
    log = cache_dir() / "build-failure.log"
    try:
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_text(f"{what} failed (exit {returncode})\n$ {' '.join(cmd)}\n{output}")
        where = f"; compiler output in {log}"
    except OSError:
        where = ""
    last = next((ln for ln in reversed(output.strip().splitlines()) if "error" in ln.lower()), "")
    return BuildError(f"{what} failed (exit {returncode}){where}" + (f": {last.strip()[:200]}" if last else ""))


def _run(cmd: list[str], what: str, cwd=None) -> str:
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if out.returncode != 0:
        raise _failed(what, cmd, out.returncode, (out.stderr or "") + (out.stdout or ""))
    return out.stdout


def _notice(msg: str) -> None:
    # a build takes minutes once: say so on stderr rather than appear to hang
    print(f"bike_pin: {msg}", file=sys.stderr, flush=True)


#: Files of a build whose SHA-256 ``build.json`` records (the ones loaded: a truncated extension module
#: would crash the process with SIGBUS when mapped); every other file's size is recorded.
HASHED_SUFFIXES = (".so", ".casadi", ".pyd", ".dylib")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def manifest(directory: Path) -> dict:
    """``{file name: [size, sha256 or None]}`` of a build directory (:data:`HASHED_SUFFIXES` hashed)."""
    out = {}
    for p in sorted(directory.iterdir()):
        if p.is_file() and p.name != "build.json":
            hashed = p.suffix in HASHED_SUFFIXES or os.access(p, os.X_OK)
            out[p.name] = [p.stat().st_size, _sha256(p) if hashed else None]
    return out


def checked_build(final: Path, report: bool = True) -> dict | None:
    """The ``build.json`` of the cache entry ``final`` when the entry is whole, else None.

    None when there is no entry; when ``build.json`` is not a JSON object, or a file it records is missing,
    of another size or another SHA-256 (a truncated ``.so``, ``.casadi``...), a notice on stderr names it
    (unless not ``report``) and None is returned: the caller rebuilds.  Checked before anything is loaded,
    so a truncated extension module is never mapped.
    """
    info = final / "build.json"
    if not info.exists():
        return None
    try:
        meta = json.loads(info.read_text())
        if not isinstance(meta, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        if report:
            _notice(f"the cache entry {info} is corrupt ({type(exc).__name__}): rebuilding it")
        return None
    files = meta.get("files")
    if not isinstance(files, dict):  # an entry of before the manifest: its build.json only
        return meta
    for name, (size, sha) in files.items():
        p = final / name
        why = ("missing" if not p.is_file() else f"{p.stat().st_size} bytes, recorded {size}"
               if p.stat().st_size != size else "another SHA-256 than recorded" if sha and _sha256(p) != sha
               else None)
        if why:
            if report:
                _notice(f"the cache entry {p} is corrupt ({why}): rebuilding it")
            return None
    return meta


def build_once(final: Path, builder: Callable[[Path], dict]) -> dict:
    """Run ``builder(tmpdir)`` unless ``final`` exists whole; publish it atomically; return its ``build.json``.

    Concurrent callers serialize on ``<final>.lock``; the first builds, the
    others find ``final`` when they get the lock.  An entry that is not whole (:func:`checked_build`)
    is rebuilt; ``build.json`` records the size and hash of every file (:func:`manifest`).
    """
    meta = checked_build(final)
    if meta is not None:
        return meta
    if fcntl is None:
        raise BuildError("building the compiled backend needs POSIX file locks (fcntl)")
    final.parent.mkdir(parents=True, exist_ok=True)
    with open(str(final) + ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            meta = checked_build(final, report=False)  # said once, above
            if meta is not None:
                return meta
            tmp = Path(tempfile.mkdtemp(prefix=final.name + ".tmp-", dir=final.parent))
            try:
                t0 = time.perf_counter()
                meta = builder(tmp)
                meta["build_s"] = time.perf_counter() - t0
                meta["files"] = manifest(tmp)
                (tmp / "build.json").write_text(json.dumps(meta, indent=1))
                if final.exists():  # a stale or corrupt entry (interrupted by hand, truncated)
                    shutil.rmtree(final)
                os.rename(tmp, final)
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
            return meta
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def generator_key(tc: Toolchain) -> str:
    return _digest(_source("generator.cpp"), tc.fingerprint(), GENERATOR_FLAGS, PINOCCHIO_DEFINES)


def generator(tc: Toolchain) -> Path:
    """Path of the compiled generator (built on first use, minutes)."""
    key = generator_key(tc)
    final = cache_dir() / f"generator-{key[:20]}"

    def build(tmp: Path) -> dict:
        _notice(f"building the compiled-dynamics generator (one time, one to a few minutes) in {final}")
        src = tmp / "generator.cpp"
        src.write_bytes(_source("generator.cpp"))
        cmd = [tc.cxx, *GENERATOR_FLAGS, *PINOCCHIO_DEFINES, *[f"-I{d}" for d in tc.include_dirs],
               str(src), "-o", str(tmp / "bp_generator"), f"-L{tc.casadi_lib_dir}", "-lcasadi",
               f"-Wl,-rpath,{tc.casadi_lib_dir}"]
        _run(cmd, "compiling the generator")
        return dict(kind="generator", key=key, toolchain=json.loads(tc.fingerprint()))

    build_once(final, build)
    return final / "bp_generator"


def model_build(spec, tc: Toolchain) -> Path:
    """Directory of the model build of ``spec`` (extension module and ``.casadi`` files)."""
    gen = generator(tc)
    # this file too: it holds the compile commands and the macros passed to wrapper.c
    key = _digest(generator_key(tc), spec.text, _source("wrapper.c"), _source("build.py"), GENERATED_FLAGS,
                  tc.python_include)
    final = cache_dir() / f"model-{key[:20]}"
    modname = f"_bp_{key[:20]}"

    def build(tmp: Path) -> dict:
        _notice(f"building the compiled dynamics of this bicycle structure (one time, tens of seconds) in {final}")
        (tmp / "spec.txt").write_text(spec.text)
        t0 = time.perf_counter()
        out = _run([str(gen), str(tmp / "spec.txt"), str(tmp)], "running the generator")
        t1 = time.perf_counter()
        gen_info = json.loads(out.strip().splitlines()[-1])
        (tmp / "wrapper.c").write_bytes(_source("wrapper.c"))
        idx = spec.text.split("\n")
        fields = {ln.split()[0]: ln.split()[1:] for ln in idx if ln}
        # the actuated coordinates' seed indices: tau_pin holds Pinocchio indices, seed_of_pin maps them
        seed_of = {k: int(s) for k, s in enumerate(fields["seed_of_pin"])}
        macros = [f"-DNQ={fields['nq'][0]}", f"-DNS={fields['nq'][2]}", f"-DNT={fields['nq'][4]}",
                  f"-DDEP_INIT={{{','.join(fields['dep'])}}}", f"-DFAR_INIT={{{','.join(fields['shift'])}}}",
                  f"-DTAU_INIT={{{','.join(str(seed_of[int(k)]) for k in fields['tau_pin'])}}}",
                  f"-DMODNAME={modname}"]
        cc = [tc.cxx, "-x", "c", "-std=c99", *GENERATED_FLAGS, f"-I{tmp}"]
        jobs = [(cc + ["-c", str(tmp / "gen_djac.c"), "-o", str(tmp / "gen_djac.o")], "compiling gen_djac.c"),
                (cc + ["-c", str(tmp / "gen_jac.c"), "-o", str(tmp / "gen_jac.o")], "compiling gen_jac.c"),
                (cc + ["-c", str(tmp / "gen_main.c"), "-o", str(tmp / "gen_main.o")], "compiling gen_main.c"),
                (cc + [f"-I{tc.python_include}", *macros, "-c", str(tmp / "wrapper.c"), "-o",
                       str(tmp / "wrapper.o")], "compiling wrapper.c")]
        procs = [(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True), what, cmd)
                 for cmd, what in jobs]
        failure = None
        for p, what, cmd in procs:
            _, err = p.communicate()
            if p.returncode != 0 and failure is None:
                failure = _failed(what, cmd, p.returncode, err)
        if failure is not None:
            raise failure
        so = tmp / f"{modname}{tc.ext_suffix}"
        _run([tc.cxx, "-shared", str(tmp / "wrapper.o"), str(tmp / "gen_main.o"), str(tmp / "gen_jac.o"),
              str(tmp / "gen_djac.o"), "-o", str(so), "-lm"], "linking the extension")
        t2 = time.perf_counter()
        for f in ("gen_main.o", "gen_jac.o", "gen_djac.o", "wrapper.o"):
            (tmp / f).unlink()
        return dict(kind="model", key=key, module=modname, extension=so.name, generator=gen_info,
                    generate_s=t1 - t0, compile_s=t2 - t1, toolchain=json.loads(tc.fingerprint()))

    build_once(final, build)
    return final
