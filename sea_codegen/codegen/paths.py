"""Where the generated C lives: the committed ``generated/``, the build cache, and the
folder of a design's C in it.

The committed ``generated/`` folder of a source checkout (:data:`DEFAULT_GENERATED_DIR`)
holds the C of the paper's design (simulation preset, default estimator, 1 ms, 100 Hz
Tustin filters). For any other design -- or for an installed package, which has no
``generated/`` next to it -- the C is generated (CasADi, as ``sea-codegen generate``) once
into the build cache (:func:`cache_dir`), keyed by everything the C bakes in and by the
generator itself (:func:`generator_fingerprint`): :func:`generated_dir_for`.

Below the compiler (:mod:`sea_codegen.codegen.cbuild`, which builds from these folders)
and the design's loader (:mod:`sea_codegen.codegen.backend`, which uses both); it imports
neither.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sea_codegen.design import Design

DEFAULT_GENERATED_DIR = Path(__file__).resolve().parents[2] / "generated"
"""The committed ``generated/`` folder of the repository."""


def cache_dir() -> Path:
    """The build cache: ``$SEA_CODEGEN_CACHE``, ``$XDG_CACHE_HOME/sea-codegen`` or
    ``~/.cache/sea-codegen`` (not created here)."""
    env = os.environ.get("SEA_CODEGEN_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "sea-codegen"


GENERATOR_PACKAGES = ("codegen", "numeric", "derive", "gen")
"""The subpackages whose every module (with the package's top-level modules: model,
params, plant, reference, ...) takes part in writing the C: :func:`generator_sources`
(``gen/``: the generated formula modules the numeric layer evaluates)."""


def generator_sources(package: Path) -> list[Path]:
    """Every file of the package ``package`` (its folder) that decides the generated C,
    sorted: the top-level modules, every module of :data:`GENERATOR_PACKAGES` (the
    estimator's A_d and M come from ``numeric/estimator.py`` and ``numeric/exact/``,
    the model from ``gen/model_formulas.py``: a hand-picked list missed them) and the C
    templates. More files than needed only cost a cache miss; fewer reuse stale C."""
    files = [*package.glob("*.py"), *package.glob("codegen/templates/*.in")]
    for sub in GENERATOR_PACKAGES:
        files += (package / sub).rglob("*.py")
    return sorted(f for f in files if f.is_file() and "__pycache__" not in f.parts)


def fingerprint(package: Path, versions: str) -> str:
    """SHA-256 of ``versions`` and of :func:`generator_sources` (relative names and bytes)."""
    h = hashlib.sha256(versions.encode())
    for path in generator_sources(package):
        h.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes()
                 + b"\0")
    return h.hexdigest()


@functools.cache
def generator_fingerprint() -> str:
    """A hash of what writes the C (:func:`generator_sources`: the generator subpackages'
    modules and the templates) and of the CasADi and SymPy versions. Part of the cache
    key, so a cache written by another version of the generator is not reused."""
    import casadi
    import sympy

    return fingerprint(Path(__file__).resolve().parents[1],
                       f"{casadi.__version__}|{sympy.__version__}")


def _paper_design() -> Design:
    """The paper's design: the simulation preset with the defaults. The design layer is
    imported on use, so that importing :mod:`sea_codegen.codegen.cbuild` (which imports
    this module) loads no SciPy, as before."""
    from sea_codegen.design import Design
    from sea_codegen.params import SeaParams

    return Design(SeaParams.preset("simulation"))


def _baked_in(design: Design) -> tuple[object, ...]:
    """What the generated C of a design depends on."""
    from sea_codegen.numeric import baked  # on use, as above

    bic = baked.bic_step(design)
    return (design.sea, design.Ts, design.estimator, bic.cutoff_hz, bic.method,
            design.hardware.delay)


def _committed_dir() -> Path | None:
    """The repository's ``generated/``, when this package runs from a source checkout."""
    folder = DEFAULT_GENERATED_DIR
    return folder if (folder / "bic_f32_api.h").is_file() else None


def generated_dir_for(design: Design) -> Path:
    """Folder with the generated C of ``design`` (all three steps, both precisions).

    The committed ``generated/`` for the paper's design; otherwise a folder of the build
    cache, generated on first use (atomically: concurrent processes may race).
    """
    committed = _committed_dir()
    if committed is not None and _baked_in(design) == _baked_in(_paper_design()):
        return committed
    key = hashlib.sha256((repr(_baked_in(design)) + generator_fingerprint()).encode()
                         ).hexdigest()[:16]
    folder = cache_dir() / "generated" / key
    if not (folder / "bic_f32_api.h").exists():
        from sea_codegen.codegen.emit import step_designs, write_generated

        folder.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=folder.parent))
        write_generated(tmp, step_designs(design))
        try:
            tmp.rename(folder)  # atomic: a concurrent process may have won the race
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)
    return folder


def paper_generated_dir() -> Path:
    """The C of the paper's design (simulation preset, defaults): the committed
    ``generated/`` in a source checkout, else generated into the cache."""
    return generated_dir_for(_paper_design())
