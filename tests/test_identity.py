"""Identity of the generated steps (issue 30, item 8): the version, design-hash, Ts and
actuator macros of every ``<prefix>_api.h`` and of ``sea_design.h``, and the known-answer
self-test ``<prefix>_self_test`` on the host (cffi) and on the emulated Cortex-M4F."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import sea_codegen
from sea_codegen.cli import main
from sea_codegen.codegen import cbuild, emit, emulator, identity
from sea_codegen.design import Design, NoiseSpec, SafetySpec
from sea_codegen.designfile import load_design
from sea_codegen.numeric.steps import BicDesign, StepDesign, design_bic_step, design_step
from sea_codegen.params import SeaParams

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
SIM = SeaParams.preset("simulation")
DESIGNS = {d.name: d for d in emit.step_designs(Design(SIM))}
VARIANTS = [(name + suffix, real) for name in DESIGNS
            for suffix, real in (("", "double"), ("_f32", "float"))]
"""Every generated step: (prefix, C type)."""


def macros(text: str, prefix: str) -> dict[str, str]:
    """``{NAME: value text}`` of the ``#define <PREFIX>_NAME value`` lines."""
    up = prefix.upper()
    return {m.group(1): m.group(2).strip()
            for m in re.finditer(rf"^#define {up}_(\w+) (.+)$", text, re.M)}


def c_real(text: str, real: str) -> float:
    """A C floating literal's value; the float32 headers' carry ``f``."""
    if real == "float":
        assert text.endswith("f"), text
        return float(np.float32(text[:-1]))
    assert re.fullmatch(r"[-+0-9.eE]+", text), text
    return float(text)


def load(prefix: str, generated: Path = GENERATED) -> cbuild.CStep | cbuild.CBicStep:
    if prefix.startswith("bic"):
        return cbuild.load_bic_step(prefix, generated)
    return cbuild.load_step(prefix, generated)


@pytest.mark.parametrize(("prefix", "real"), VARIANTS)
def test_header_macros_agree_with_the_design(prefix: str, real: str) -> None:
    """The macros parsed from the committed header are the design's: API version, the
    package's version, the hash, Ts and the actuator (SI; float literals with f in f32)."""
    design = DESIGNS[prefix.removesuffix("_f32")]
    m = macros((GENERATED / f"{prefix}_api.h").read_text(), prefix)
    assert m["API_VERSION"] == str(identity.API_VERSION) == "3"
    assert m["GENERATOR_VERSION"] == f'"{sea_codegen.__version__}"'
    assert m["DESIGN_HASH"] == f"0x{identity.design_hash(design):08x}UL"
    cast = (lambda v: float(np.float32(v))) if real == "float" else float
    assert c_real(m["TS_S"], real) == cast(design.Ts) == cast(1e-3)
    assert m["TS_NS"].startswith("1000000L ")  # then its comment
    for name, value in design.params.as_dict().items():
        assert c_real(m[identity.PARAM_MACROS[name]], real) == cast(value), name
    assert c_real(m["M_L_KG"], real) == cast(SIM.M_l)
    if isinstance(design, BicDesign):
        assert c_real(m["CUTOFF_HZ"], real) == cast(design.cutoff_hz)
    assert int(m["SELF_TEST_FAILED"]) == identity.SELF_TEST_FAILED
    assert int(m["SELF_TEST_FAILED"]) not in (int(m["OK"]), int(m["BAD_INPUT"]),
                                              int(m["BAD_RESULT"]))


def test_the_two_variants_of_a_step_carry_one_hash() -> None:
    for name in DESIGNS:
        h = [macros((GENERATED / f"{p}_api.h").read_text(), p)["DESIGN_HASH"]
             for p in (name, name + "_f32")]
        assert h[0] == h[1]
    assert len({identity.design_hash(d) for d in DESIGNS.values()}) == 3  # the law is in it


def _seff_variants(base: StepDesign) -> dict[str, StepDesign]:
    """SEFF spring steps that differ from ``base`` in one baked-in input."""
    out = {f"actuator {k}": design_step(base.params.scaled(**{k: 1.001}), base.law, base.Ts,
                                        base.noise) for k in base.params.as_dict()}
    out["Ts"] = design_step(base.params, base.law, 0.5e-3, base.noise)
    for f in ("encoder_step", "accel_variance", "motor_force_psd"):
        noise = dataclasses.replace(base.noise, **{f: 2.0 * getattr(base.noise, f)})
        out[f"noise {f}"] = design_step(base.params, base.law, base.Ts, noise)
    noise = dataclasses.replace(base.noise, force_psd=2.0 * base.noise.force_psd_for(0))
    out["noise force_psd"] = design_step(base.params, base.law, base.Ts, noise)
    out["law"] = design_step(base.params, "seff-voigt", base.Ts, base.noise)
    return out


def test_the_hash_follows_the_safety_spec() -> None:
    """The gate, the saturation and the fault counts are baked in (issue 30): each of
    SafetySpec's values changes the hash (and the gate or the counts), the defaults
    given again do not."""
    base = DESIGNS["seff_spring"]
    h0 = identity.design_hash(base)
    assert identity.design_hash(design_step(base.params, base.law, base.Ts, base.noise,
                                            SafetySpec())) == h0
    for change in ({"gate_load_force": 50.0}, {"gate_motor_force": 20.0},
                   {"gate_sigmas": 5.0}, {"saturation_ticks": 20}, {"fault_ticks": 5}):
        d = design_step(base.params, base.law, base.Ts, base.noise, SafetySpec(**change))
        assert identity.design_hash(d) != h0, change
    bic = DESIGNS["bic"]
    assert identity.design_hash(design_bic_step(SIM, safety=SafetySpec(fault_ticks=3))) != (
        identity.design_hash(bic))


def test_the_hash_changes_with_every_baked_in_input() -> None:
    """One changed input -- each actuator parameter (B_l too), Ts, each noise value the
    Kalman gain is computed from, the law; BIC: its filter -- changes the hash; and each
    changes what is baked in (the matrices), so none is hashed needlessly."""
    base = DESIGNS["seff_spring"]
    h0 = identity.design_hash(base)
    for what, d in _seff_variants(base).items():
        assert identity.design_hash(d) != h0, what
        assert not (d.A_d.shape == base.A_d.shape and np.array_equal(d.A_d, base.A_d)
                    and np.array_equal(d.B_d, base.B_d) and np.array_equal(d.M, base.M)), what
    bic = DESIGNS["bic"]
    b0 = identity.design_hash(bic)
    changed = [design_bic_step(SIM.scaled(B_l=1.001)), design_bic_step(SIM, 0.5e-3),
               design_bic_step(SIM, 1e-3, 50.0), design_bic_step(SIM, 1e-3, 100.0, "zoh")]
    assert all(identity.design_hash(d) != b0 for d in changed)


def test_the_hash_is_unchanged_by_what_is_not_baked_in() -> None:
    """The same inputs give the same hash (a design made again, from a fresh object); noise
    values the step's model does not use (support accelerometer, gravity) leave both its
    Kalman gain and its hash alone."""
    base = DESIGNS["seff_spring"]
    again = design_step(SeaParams(**SIM.as_dict()), "seff-spring", 1e-3, NoiseSpec())
    assert identity.design_hash(again) == identity.design_hash(base)
    unused = dataclasses.replace(base.noise, support_accel_variance=0.01,
                                 gravity_psd=2.0 * base.noise.gravity_psd)
    d = design_step(base.params, base.law, base.Ts, unused)
    assert np.array_equal(d.M, base.M) and np.array_equal(d.A_d, base.A_d)
    assert identity.design_hash(d) == identity.design_hash(base)
    assert identity.design_hash(DESIGNS["bic"]) == identity.design_hash(
        emit.step_designs(Design(SIM, estimator=unused))[2])


def test_the_hash_covers_exactly_the_listed_inputs() -> None:
    """What is hashed, written out (a new baked-in input must be added here and there)."""
    assert set(identity.hash_inputs(DESIGNS["seff_spring"])) == {"step", "Ts", "actuator",
                                                                 "noise", "safety"}
    assert set(identity.hash_inputs(DESIGNS["bic"])) == {"step", "Ts", "actuator", "filter",
                                                         "safety"}
    assert set(identity.hash_inputs(DESIGNS["bic"])["safety"]) == {  # type: ignore[arg-type]
        "gate", "saturation_ticks", "fault_ticks", "budget", "encoder_step"}
    assert identity.hash_inputs(DESIGNS["seff_spring"])["actuator"] == {
        k: v.hex() for k, v in SIM.as_dict().items()}


def test_sea_design_h_carries_the_hash_of_its_step(tmp_path: Path) -> None:
    """``sea_design.h`` of ``generate --design`` has the identity of the step it is for; a
    firmware's _Static_assert of the two compiles, and fails to against a step generated
    from another design (the committed generated/)."""
    src = ROOT / "examples" / "my_design.toml"
    out = tmp_path / "c"
    assert main(["generate", "--design", str(src), "--out", str(out)]) == 0
    sea = macros((out / "sea_design.h").read_text(), "sea_design")
    step = macros((out / "seff_spring_f32_api.h").read_text(), "seff_spring_f32")
    design = load_design(src)
    assert sea["STEP"] == '"seff_spring_f32"'
    assert sea["HASH"] == step["DESIGN_HASH"] == (
        f"0x{identity.design_hash(emit.step_designs(design)[0]):08x}UL")
    assert sea["API_VERSION"] == step["API_VERSION"]
    assert sea["GENERATOR_VERSION"] == step["GENERATOR_VERSION"]
    assert c_real(sea["TS_S"], "float") == c_real(step["TS_S"], "float")
    assert sea["TS_NS"] == "1000000L" and step["TS_NS"].startswith("1000000L ")
    prog = tmp_path / "check.c"
    prog.write_text('#include "seff_spring_f32_api.h"\n#include "sea_design.h"\n'
                    "_Static_assert(SEA_DESIGN_HASH == SEFF_SPRING_F32_DESIGN_HASH, \"one"
                    " generation\");\n_Static_assert(SEA_DESIGN_API_VERSION =="
                    " SEFF_SPRING_F32_API_VERSION, \"one API\");\nint main(void) { return 0; }\n")
    other = tmp_path / "other"
    other.mkdir()
    shutil.copy(GENERATED / "seff_spring_f32_api.h", other)
    shutil.copy(out / "sea_design.h", other)
    for folder, ok in ((out, True), (other, False)):
        r = subprocess.run(["cc", "-std=c11", "-Wall", "-Werror", "-I", str(folder), "-c",
                            str(prog), "-o", str(tmp_path / "check.o")],
                           capture_output=True, text=True)
        assert (r.returncode == 0) == ok, r.stderr
        if not ok:
            assert "one generation" in r.stderr


@pytest.mark.parametrize(("prefix", "real"), VARIANTS)
def test_self_test_passes_on_the_host(prefix: str, real: str) -> None:
    """``<prefix>_self_test`` returns OK; the step's own u and final state from the known
    answer's inputs are within a twentieth of the tolerance (the margin of TOL_REL)."""
    c = load(prefix)
    assert c.self_test() == 0
    ka = identity.known_answer(DESIGNS[prefix.removesuffix("_f32")], real)
    K = c.all_gains(ka.tuning)
    if isinstance(c, cbuild.CBicStep):
        c.init(*ka.init)
    else:
        assert c.reset(ka.init) == 0  # the start state whose terms count (identity)
    out = [c.step(y, K, ka.u_max, r) for y, r in zip(ka.y, ka.r, strict=True)]
    assert [o[0] for o in out] == list(ka.status) == [0] * 8 + [4]  # the last one rejected
    u = np.array([o[1] for o in out], dtype=np.float64)
    if not isinstance(c, cbuild.CBicStep):
        assert c.applied(0.5 * u[-1]) == 0  # the self-test then tells half the last force
    state = (np.concatenate([c.state(), c.reference_state()])
             if isinstance(c, cbuild.CBicStep) else c.state())
    assert np.all(np.abs(u - ka.u) <= 0.05 * ka.tol), (u - ka.u) / ka.tol
    assert np.all(np.abs(state - ka.state) <= 0.1 * ka.state_tol)
    assert np.sum(np.abs(ka.u) == ka.u_max) >= 1  # the clamp is exercised


def _corrupt(dst: Path, prefix: str, file: str, pick: str, factor: float) -> str:
    """Copy the generated step ``prefix`` into ``dst`` with the first literal after the
    text ``pick`` in ``file`` (``pick`` a literal: that one) multiplied by ``factor``;
    return that literal."""
    dst.mkdir(parents=True, exist_ok=True)
    for f in GENERATED.glob(f"{prefix}*"):
        shutil.copy(f, dst / f.name)
    text = (dst / file).read_text()
    m = re.compile(r"(?<![\w.])(\d+\.\d+e[+-]\d+)f?").search(text, text.index(pick))
    assert m is not None
    value = float(m.group(1))
    (dst / file).write_text(text[:m.start(1)] + f"{value * factor:.16e}" + text[m.end(1):])
    return m.group(1)


@pytest.mark.parametrize(("prefix", "file", "pick"), [
    ("seff_spring_f32", "seff_spring_f32_api.c", "/* measurement update:"),  # Kalman gain
    # the time update of the rejected tick (its own function): A_d[0][0]
    ("seff_spring_f32", "seff_spring_f32_api.c", "9.9780663610745834e-01"),
    # a term of A_d that moves no u of the 8 ticks by the tolerance: the state check
    ("seff_spring_f32", "seff_spring_f32_api.c", "4.9836601231391560e-04"),
    ("seff_voigt_f32", "seff_voigt_f32.c", "4.0292134831460675e+00"),  # a gain formula
    ("bic_f32", "bic_f32_api.c", "the law"),
    ("seff_spring", "seff_spring_api.c", "/* time update: x_pred_next = A_d x_post"),
])
def test_self_test_fails_for_a_corrupted_step(tmp_path: Path, prefix: str, file: str,
                                             pick: str) -> None:
    """One baked-in constant off by 1 % (a flipped digit, a stale file): the self-test
    returns SELF_TEST_FAILED; the same step unpatched passes (the first test)."""
    _corrupt(tmp_path / "c", prefix, file, pick, 1.01)
    assert load(prefix, tmp_path / "c").self_test() == identity.SELF_TEST_FAILED


def _run_self_test(elf: Path, workdir: Path) -> list[int]:
    workdir.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(emulator._qemu_cmd(elf), cwd=workdir, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    return [int(v) for v in np.frombuffer((workdir / "fw_out.bin").read_bytes(), "<i4")]


@pytest.mark.embedded
def test_self_test_on_the_emulated_m4f(tmp_path: Path) -> None:
    """``firmware/self_test.c`` on QEMU mps2-an386: the three float32 self-tests return OK
    (the ELF has no double arithmetic); built from a step with one corrupted constant,
    that step's returns SELF_TEST_FAILED, the others OK. Built with either -ffp-contract
    (off, build.sh's default, and fast: fused multiply-adds round otherwise)."""
    if not emulator.toolchain_available():
        pytest.fail("arm-none-eabi-gcc / qemu-system-arm missing: `make toolchain`")
    for contract in ("off", "fast"):
        elfs = tmp_path / f"fw_{contract}"
        emulator.build_firmware(elfs, fp_contract=contract)
        assert emulator.double_precision_symbols(elfs / "self_test.elf") == []
        assert _run_self_test(elfs / "self_test.elf", tmp_path / f"run_{contract}") == [0, 0, 0]
    bad = tmp_path / "bad"
    shutil.copytree(GENERATED, bad)
    _corrupt(tmp_path / "one", "seff_voigt_f32", "seff_voigt_f32_api.c", "/* measurement update:",
             1.01)
    shutil.copy(tmp_path / "one" / "seff_voigt_f32_api.c", bad)
    emulator.build_firmware(tmp_path / "fw_bad", bad)
    assert _run_self_test(tmp_path / "fw_bad" / "self_test.elf", tmp_path / "run_bad") == [
        0, identity.SELF_TEST_FAILED, 0]
    # firmware/example.c runs the self-test before anything else: built from the corrupted
    # step its main returns 1 (no gains logged, no tick, the start-up code idles); the
    # same example from the good step runs every tick
    voigt = (SeaParams.preset("simulation").k, 4000.0, 60.0, SeaParams.preset("simulation").B_l)
    ys = np.zeros((5, 2))
    good = emulator.run_firmware(tmp_path / "fw_off" / "seff_voigt.elf", ys, voigt, 50.0, 6,
                                 10, tmp_path / "ex_good")
    assert len(good.status) == len(ys)
    with pytest.raises(emulator.EmulatorError, match="did not finish"):
        emulator.run_firmware(tmp_path / "fw_bad" / "seff_voigt.elf", ys, voigt, 50.0, 6, 10,
                              tmp_path / "ex_bad", timeout_s=3.0)
    out = tmp_path / "ex_bad" / "fw_out.bin"
    assert not out.exists() or out.stat().st_size == 0


def test_the_docs_identity_checks_compile_and_run(tmp_path: Path) -> None:
    """docs/embedding.md "Identity and self-test": its static assertions compile (C11,
    strict) with the step and the sea_design.h of one `generate --design`, and its start-up
    call of the self-test passes; with a sea_design.h of another design they do not
    compile."""
    doc = (ROOT / "docs" / "embedding.md").read_text(encoding="utf-8")
    section = doc[doc.index("## Identity and self-test"):doc.index("## Build fragments")]
    blocks = re.findall(r"```c\n(.*?)```", section, re.S)
    assert len(blocks) == 2
    out = tmp_path / "c"
    assert main(["generate", "--design", str(ROOT / "examples" / "my_design.toml"),
                 "--out", str(out)]) == 0
    prog = tmp_path / "start.c"
    prog.write_text(blocks[0] + "static int failed;\n"
                    "static void fault(const char *why) { (void)why; failed = 1; }\n"
                    "int main(void) {\n" + blocks[1] + "return failed;\n}\n")
    exe = tmp_path / "start"
    cmd = ["cc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I",
           str(out), str(prog), str(out / "seff_spring_f32.c"),
           str(out / "seff_spring_f32_api.c"), "-o", str(exe), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert subprocess.run([str(exe)]).returncode == 0
    mixed = tmp_path / "mixed"  # the committed step (the paper's design), my_design's header
    shutil.copytree(GENERATED, mixed)
    shutil.copy(out / "sea_design.h", mixed)
    cmd = [str(mixed) if a == str(out) else a.replace(str(out), str(mixed)) for a in cmd]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode != 0 and "different generations" in r.stderr


def test_the_exact_references_agree_with_the_plain_ones() -> None:
    """The known-answer vectors come from references whose products are correctly rounded
    (``exact=True``: BLAS's last digits must not reach the printed numbers, see
    test_exact's BLAS test); they are the same steps, to rounding."""
    from sea_codegen.numeric.steps import design_bic_step, design_step
    from sea_codegen.params import SeaParams
    from sea_codegen.reference import BicReference, ReferenceStep

    sea = SeaParams.preset("simulation")
    rng = np.random.default_rng(3)
    dev = np.column_stack([5e-6 * rng.normal(size=50), rng.normal(size=50)])
    seff = design_step(sea, "seff-spring")
    K = ReferenceStep(seff).all_gains((2 * sea.k, 4000.0, 60.0))
    r = 1e-3 * rng.normal(size=(50, seff.n_ref))
    plain, exact = ReferenceStep(seff), ReferenceStep(seff, exact=True)
    for di, ri in zip(dev, r, strict=True):
        yi = seff.C @ plain.x_pred + di  # within the gate
        a, b = plain.step(yi, K, 50.0, ri), exact.step(yi, K, 50.0, ri)
        assert a[0] == b[0] == 0 and abs(a[1] - b[1]) <= 1e-9 * (1 + abs(a[1]))
    bic = design_bic_step(sea, 1e-3)
    Kb = BicReference(bic).all_gains((1.0, 0.01, sea.k, 0.0, 1.0, 0.0, 0.0))
    plain_b, exact_b = BicReference(bic), BicReference(bic, exact=True)
    for di in dev:
        yb = 0.2 * np.array([di[0], 0.9 * di[0]])  # within the reading check
        a, b = plain_b.step(yb, Kb, 50.0), exact_b.step(yb, Kb, 50.0)
        assert a[0] == b[0] == 0 and abs(a[1] - b[1]) <= 1e-9 * (1 + abs(a[1]))
    assert np.allclose(plain.state(), exact.state(), rtol=1e-9, atol=1e-15)
