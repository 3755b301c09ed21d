"""The hand-written SEFF spring step with API 3's supervision
(``benchmarks/hand_seff_spring_api3.c``) behind the generated step's wrapper, for the tests
that hold it to the generated step's contract.

The hand step works on the generated state struct, so it is built into a copy of the
generated ``seff_spring_f32`` sources in the generated step's place (the generated
definition renamed): :class:`~sea_codegen.codegen.cwrap.CStep`'s ``step``, ``run`` and
``self_test`` then run the hand step, ``_init``, ``_reset``, ``_gains``, ``_slew``,
``_predict`` and ``_applied`` stay the generated ones. The matrices are the bench's
(``baseline_matrices.h`` of ``bench_step._matrices_header``, the simulation preset's).
"""

from __future__ import annotations

import hashlib
import re
import shutil
import tempfile
from pathlib import Path

from sea_codegen.codegen.cbuild import load_step
from sea_codegen.codegen.cwrap import CStep
from sea_codegen.numeric.steps import design_step
from sea_codegen.params import SeaParams
from tests._bench import BENCHMARKS, load_bench

GENERATED = BENCHMARKS.parent / "generated"
NAME = "seff_spring_f32"
HAND_FILES = ("hand_seff_spring_api3.c", "hand_seff_spring_api3.h", "hand_seff_spring_tick.h")
DEFINITION = re.compile(rf"^(\w[\w ]*[ *]){NAME}_step\(", re.M)
"""The start of the generated step's definition (at the start of a line: its calls are
indented), renamed in the copy."""


def hand3_sources(work: Path) -> Path:
    """``work`` filled with the generated ``seff_spring_f32`` sources whose ``_step`` is the
    hand-written one (the generated definition renamed ``_generated_step``)."""
    for f in GENERATED.glob(f"{NAME}*"):
        shutil.copy(f, work / f.name)
    for name in HAND_FILES:
        shutil.copy(BENCHMARKS / name, work / name)
    design = design_step(SeaParams.preset("simulation"), "seff-spring")
    header = load_bench("bench_step")._matrices_header(design, "float")
    (work / "baseline_matrices.h").write_text(header, encoding="utf-8")
    api = work / f"{NAME}_api.c"
    text = api.read_text(encoding="utf-8")
    text, n = DEFINITION.subn(rf"\g<1>{NAME}_generated_step(", text)
    assert n == 1, f"not one definition of {NAME}_step at the start of a line: {n}"
    api.write_text(text + f"\n/* the hand-written step in the generated one's place */\n"
                   f"#define hand3_step {NAME}_step\n#include \"hand_seff_spring_api3.c\"\n",
                   encoding="utf-8")
    return work


def load_hand3() -> CStep:
    """The generated SEFF spring float32 API with the hand-written ``_step`` (a fresh
    state; the build cached as the generated steps', keyed also by the hand files)."""
    with tempfile.TemporaryDirectory() as tmp:
        work = hand3_sources(Path(tmp))
        key = hashlib.sha256(b"".join((work / f).read_bytes() for f in
                                      (*HAND_FILES, "baseline_matrices.h"))).hexdigest()
        return load_step(NAME, generated_dir=work,
                         extra_cflags=(f"-DSEA_HAND3_SOURCES={key[:16]}",))
