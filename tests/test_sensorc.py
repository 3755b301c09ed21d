"""The generated C of the sensor sets other than the paper's (issue 27, item 3;
``codegen/sensorc.py``): the header documents ``y[N_Y]`` and defines ``<PREFIX>_N_Y``, a
gate and a ``REJECT_*`` bit per sensor; the host build (cffi, the strict flags) gives the
NumPy reference's tick within the float64 and float32 error bounds, its status bits per
sensor, and its known-answer self-test passes; the two-encoder build is clean under the
wide warnings (-Werror), calls no library and has no double arithmetic in float32, and its
MISRA findings are those docs/misra.md records. The paper's files are the golden test's
(``tests/test_codegen.py``: byte-identical)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sea_codegen.codegen import cbuild, emit
from sea_codegen.codegen.cwrap import CStep
from sea_codegen.design import Controller, Design, NoiseSpec
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.numeric import baked
from sea_codegen.numeric.steps import StepDesign
from sea_codegen.params import SeaParams
from sea_codegen.reference import (
    OK,
    REJECT_BITS,
    REJECTED,
    U_F32,
    U_F64,
    ReferenceStep,
    reject_bits,
    step_error_bound,
)
from sea_codegen.sensors import SensorSet
from tests.test_emit import ARM, COMPILERS, WARNINGS, _compile, _need

SIM = SeaParams.preset("simulation")
SETS = {"ME+LE": ("motor_encoder", "load_encoder"), "ME": ("motor_encoder",),
        "ME+LA+LE": ("motor_encoder", "load_accel", "load_encoder"),
        "all": ("motor_encoder", "load_accel", "load_encoder", "spring_torque")}
TWO_ENCODERS = Design(SIM, Controller(SEFF_SPRING, 2 * SIM.k, P=4000.0, D=60.0, u_max=60.0),
                      NoiseSpec(sensors=SensorSet(SETS["ME+LE"])))
"""A two-encoder design (generated in full: the firmware build takes all three steps)."""


def design_of(key: str) -> Design:
    return TWO_ENCODERS if key == "ME+LE" else Design(
        SIM, Controller(SEFF_SPRING, 2 * SIM.k, P=4000.0, D=60.0, u_max=60.0),
        NoiseSpec(sensors=SensorSet(SETS[key])))


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Each set's generated C (the two-encoder design's three steps and sea_design.h; the
    other sets' seff_spring)."""
    out = {}
    for key in SETS:
        d = design_of(key)
        folder = tmp_path_factory.mktemp(key.replace("+", "_"))
        steps = emit.step_designs(d)
        emit.write_generated(folder, steps if key == "ME+LE" else steps[:1],
                             design=d if key == "ME+LE" else None)
        out[key] = folder
    return out


def step_of(key: str) -> StepDesign:
    return baked.seff_step(design_of(key))


@pytest.mark.parametrize("key", sorted(SETS))
def test_the_header_documents_the_set(folders: dict[str, Path], key: str) -> None:
    d = step_of(key)
    h = (folders[key] / "seff_spring_f32_api.h").read_text()
    assert f"#define SEFF_SPRING_F32_N_Y {d.n_y} " in h
    assert re.search(rf"^ \*   y\[{d.n_y}\] ", h, re.M)
    assert f"const float y[{d.n_y}]" in h and f"const float y0[{d.n_y}]" in h
    for j, o in enumerate(d.outputs):
        assert f"#define SEFF_SPRING_F32_REJECT_{o.upper()} {REJECT_BITS[j]} " in h
        gate = re.search(rf"^#define SEFF_SPRING_F32_GATE_{o.upper()} (\S+)f ", h, re.M)
        assert gate is not None and float(gate.group(1)) == float(d.gate.bound[j])
        assert o in h.split("Units (SI)")[1].split("r[")[0]  # in y's documentation
    want = 1 | 2 | 32 | sum(REJECT_BITS[: d.n_y])
    assert f"#define SEFF_SPRING_F32_REJECTED {want} " in h
    assert len(re.findall(r"^#define SEFF_SPRING_F32_REJECT_\w+ \d+", h, re.M)) == d.n_y


def test_the_status_bits_are_distinct() -> None:
    """Each sensor's bit is a bit of its own, none of them the other statuses' (BAD_INPUT 1,
    BAD_RESULT 2, SATURATED 16, FAULT 32), the paper's two as before (4, 8)."""
    from sea_codegen.reference import BAD_INPUT, BAD_RESULT, FAULT, SATURATED

    bits = [BAD_INPUT, BAD_RESULT, SATURATED, FAULT, *REJECT_BITS]
    assert all(b & (b - 1) == 0 for b in bits) and len(set(bits)) == len(bits)
    assert REJECT_BITS[:2] == (4, 8) and REJECTED == sum(bits) - SATURATED


def test_the_paper_header_has_no_n_y() -> None:
    """The paper's files stay as they were (the golden test holds them byte for byte)."""
    h = (Path(__file__).resolve().parent.parent / "generated"
         / "seff_spring_f32_api.h").read_text()
    assert "_N_Y" not in h and "REJECT_A_L 8 " in h


def load(folders: dict[str, Path], key: str, suffix: str) -> CStep:
    return cbuild.load_step("seff_spring" + suffix, generated_dir=folders[key])


def _as_seen(v: np.ndarray, f32: bool) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    return a.astype(np.float32).astype(np.float64) if f32 else a


@pytest.mark.parametrize("suffix", ["", "_f32"])
@pytest.mark.parametrize("key", sorted(SETS))
def test_the_c_is_the_reference_within_the_bound(folders: dict[str, Path], key: str,
                                                 suffix: str) -> None:
    """From the same state, 300 ticks of readings within the gate: the same status, u,
    x_post and next state within the rigorous bound of step_error_bound (the C type's unit
    roundoff); the self-test passes."""
    d, c = step_of(key), load(folders, key, suffix)
    f32 = suffix == "_f32"
    assert c.n_y == d.n_y and c.self_test() == OK
    ref = ReferenceStep(d)
    K = _as_seen(ref.all_gains((2 * SIM.k, 4000.0, 60.0)), f32)
    rng = np.random.default_rng(27)
    scale = np.array([0.1, 1e-3, 0.1, 1e-3, 5.0])
    worst = 0.0
    for _ in range(300):
        x = _as_seen(scale * rng.standard_normal(d.n), f32)
        y = _as_seen(d.C @ x + d.gate.bound * rng.uniform(-0.9, 0.9, d.n_y), f32)
        u_max = float(_as_seen(np.array([10.0 ** rng.uniform(0, 3)]), f32)[0])
        assert c.reset(x) == OK and ref.reset(x) == OK
        sc, uc, xc = c.step(y, K, u_max)
        sr, ur, xr = ref.step(y, K, u_max)
        assert sc == sr == OK or sc == sr, (sc, sr)
        u_raw = float(-(K[: d.n] @ xr))
        b = step_error_bound(d, x, y, K[: d.n], xr, u_raw, unit=U_F32 if f32 else U_F64)
        assert abs(uc - ur) <= b.u
        assert np.all(np.abs(xc - xr) <= b.x_post)
        assert np.all(np.abs(c.state() - ref.state()) <= b.x_pred)
        worst = max(worst, abs(uc - ur) / b.u if b.u else 0.0)
    assert worst > 0.0 or not f32  # the float32 step does round


@pytest.mark.parametrize("key", sorted(SETS))
def test_each_sensors_fault_is_its_own_bit(folders: dict[str, Path], key: str) -> None:
    """Per sensor, a NaN, an infinity or a reading 1.5 gates off gives that sensor's bit
    alone (in the C and the reference), the held force, the state predicted with it (kept
    finite), x_post NaN; two bad sensors give both bits; every bit is in REJECTED."""
    d, c = step_of(key), load(folders, key, "")
    ref = ReferenceStep(d)
    K = ref.all_gains((2 * SIM.k, 4000.0, 60.0))
    x = np.array([0.01, 2e-4, -0.02, 1e-4, 1.5])
    y_good = d.C @ x
    for j in range(d.n_y):
        for bad in (np.nan, np.inf, y_good[j] + 1.5 * float(d.gate.bound[j])):
            y = y_good.copy()
            y[j] = bad
            assert c.reset(x) == OK and ref.reset(x) == OK
            c.slew(0.0)
            sc, uc, xc = c.step(y, K, 50.0)
            sr, ur, _ = ref.step(y, K, 50.0)
            assert sc == sr == REJECT_BITS[j] and sc & REJECTED, (j, bad, sc, sr)
            assert uc == ur == 0.0 and np.all(np.isnan(xc))  # the held force after a reset
            np.testing.assert_allclose(c.state(), d.A_d @ x, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(ref.state(), d.A_d @ x, rtol=1e-12, atol=1e-15)
    if d.n_y > 1:
        y = y_good.copy()
        y[0] = y[-1] = np.nan
        assert c.reset(x) == OK
        assert c.step(y, K, 50.0)[0] == REJECT_BITS[0] | REJECT_BITS[d.n_y - 1] == reject_bits(
            [True] + [False] * (d.n_y - 2) + [True])
    assert c.reset(x) == OK and ref.reset(x) == OK
    assert c.predict(1.0) == ref.predict(1.0) == OK
    st = c.supervision()
    assert st["n_rej"] == 1 and st["fault"] == 0


def test_a_fault_latches_with_every_sensors_bit(folders: dict[str, Path]) -> None:
    """_predict's run of rejected ticks latches FAULT with the bits of all the set's
    sensors, in the C as in the reference."""
    d, c = step_of("all"), load(folders, "all", "")
    ref = ReferenceStep(d)
    statuses = set()
    for _ in range(d.safety.fault_ticks):
        statuses.add((c.predict(0.0), ref.predict(0.0)))
    assert (32 | sum(REJECT_BITS), 32 | sum(REJECT_BITS)) in statuses


def test_start_is_the_rest_map(folders: dict[str, Path]) -> None:
    """_start sets the state the reference's start gives (the design's rest map): a
    two-encoder set reads the spring's deflection at power-up."""
    d, c = step_of("ME+LE"), load(folders, "ME+LE", "")
    ref = ReferenceStep(d)
    y0 = np.array([1e-3, 0.8e-3])
    assert c.start(y0) == ref.start(y0) == OK
    np.testing.assert_allclose(c.state(), ref.state(), rtol=1e-15)
    assert c.state()[d.state.index("x_l")] == 0.8e-3
    assert c.state()[d.state.index("f_ext")] == pytest.approx(SIM.k * 0.2e-3, rel=1e-12)
    assert c.start([1e-3, np.nan]) != OK


@pytest.mark.parametrize("std", ["c99", "c11"])
@pytest.mark.parametrize("compiler", sorted(COMPILERS))
def test_a_two_encoder_build_is_warning_free(folders: dict[str, Path], compiler: str,
                                             std: str, tmp_path: Path) -> None:
    cc = COMPILERS[compiler]
    _need(cc[0])
    for src in sorted(folders["ME+LE"].glob("*.c")):
        _compile(cc, src, tmp_path / "a.o", f"-std={std}", "-O2", *WARNINGS)


def _double_insn(line: str, arm: bool) -> bool:
    """A double-precision instruction in a line of objdump: on the M4F a VFP instruction
    (``v...``) on ``.f64`` or a ``d`` register; on x86 an ``*sd`` or a conversion."""
    parts = line.split("\t")
    if len(parts) < 3:
        return False
    text = " ".join(parts[2:]).split()
    if not text:
        return False
    insn, ops = text[0], " ".join(text[1:])
    if arm:  # (vpush/vpop {d8}: the callee-saved s16, s17, no arithmetic)
        return insn.startswith("v") and (".f64" in insn or (
            not insn.startswith(("vpush", "vpop"))
            and re.search(r"(^|[\s,{])d\d{1,2}([\s,}]|$)", ops) is not None))
    return insn.endswith("sd") or insn in ("cvtss2sd", "cvtsd2ss") or insn.startswith("fld")


def test_the_double_check_can_fail() -> None:
    assert _double_insn(" 10:\tee27 0b06 \tvmul.f64\td0, d7, d6", arm=True)
    assert _double_insn(" 10:\tf2 0f 59 c1 \tmulsd  %xmm1,%xmm0", arm=False)
    assert not _double_insn(" 42c:\td160      \tbne.n\t4f0 <x+0x3dc>", arm=True)
    assert not _double_insn(" 10:\tee27 0a86 \tvmul.f32\ts0, s15, s12", arm=True)
    assert not _double_insn(" 116:\ted2d 8b02 \tvpush\t{d8}", arm=True)
    assert _double_insn(" 116:\ted2d 8b02 \tvmov\td8, r0, r1", arm=True)


@pytest.mark.parametrize("key", ["ME+LE", "all", "rotary:gyro", "rotary:mounted"])
@pytest.mark.parametrize("compiler", ["arm-none-eabi-gcc", "gcc"])
def test_the_float32_step_calls_nothing_and_has_no_double(
        folders: dict[str, Path], rotary_folders: dict[str, Path], compiler: str, key: str,
        tmp_path: Path) -> None:
    """No symbol from outside the step's own files, no double-precision instruction
    (Cortex-M4F: no __aeabi_d*, no VFP .f64 or d register; x86: no *sd); also for issue
    28's sets on the rotary joint (the gyroscope, the accelerometer at a radius)."""
    cc = COMPILERS[compiler]
    _need(cc[0])
    arm = "arm" in compiler
    folder = (rotary_folders[key.split(":")[1]] if key.startswith("rotary:")
              else folders[key])
    for src in sorted(folder.glob("seff_spring_f32*.c")):
        obj = tmp_path / (src.stem + ".o")
        _compile(cc, src, obj, "-std=c99", "-O2", "-ffp-contract=off", "-Wdouble-promotion",
                 "-Werror")
        nm = "arm-none-eabi-nm" if arm else "nm"
        out = subprocess.run([nm, "--undefined-only", str(obj)], capture_output=True,
                             text=True, check=True).stdout.split()
        assert [s for s in out if s != "U" and not s.startswith("seff_spring_f32")] == []
        asm = subprocess.run(["arm-none-eabi-objdump" if arm else "objdump", "-d", str(obj)],
                             capture_output=True, text=True, check=True).stdout
        bad = [ln for ln in asm.splitlines() if _double_insn(ln, arm)]
        assert not bad, bad[:5]
    assert ARM[0] == "-mcpu=cortex-m4"


@pytest.mark.slow
def test_a_two_encoder_builds_misra_findings_are_recorded(folders: dict[str, Path]) -> None:
    """cppcheck's MISRA findings over the two-encoder folder: no rule beyond docs/misra.md's
    record, none more often than there (the record counts the paper's generated/, the same
    templates) but rule 2.5 (an unused macro, advisory), 4 more: the <PREFIX>_N_Y of the
    four SEFF headers, part of the public interface like _N and _N_REF."""
    from tests.test_misra import RECORD, findings, needs_cppcheck, recorded

    if needs_cppcheck.args[0]:
        pytest.skip("cppcheck is not installed")
    found = findings(folders["ME+LE"])
    record = recorded(RECORD.read_text(encoding="utf-8"))
    more = {k: v - record[k] for k, v in found.items() if v > record[k]}
    assert found and more == {"2.5": 4}, more


def test_generate_refuses_a_set_that_cannot_see_the_state(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]
                                                          ) -> None:
    """Item 6 at design time: a design file whose set loses observability (a torque sensor
    and an accelerometer without the motor encoder: a common shift of x_m and x_l gives the
    same readings) is refused by `generate --design` with the reason, one line, exit code
    2, nothing written; the same file with the motor encoder generates."""
    from sea_codegen import designfile
    from sea_codegen.cli import main

    path = designfile.save(TWO_ENCODERS, tmp_path / "d.toml")
    text = path.read_text()
    assert 'sensors = ["motor_encoder", "load_encoder"]' in text
    path.write_text(text.replace('sensors = ["motor_encoder", "load_encoder"]',
                                 'sensors = ["load_accel", "spring_torque"]'))
    out = tmp_path / "c"
    assert main(["generate", "--design", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot see the whole state (not observable: x_m and x_l " \
        "shifted together give the same readings): add motor_encoder" in err[0], err
    assert not out.exists()


JOINT = SeaParams.preset("walkman-2300")
ROTARY = {  # issue 28's sensors on a rotary joint (k_des = k, P = D = 0: a stable loop)
    "gyro": NoiseSpec(sensors=SensorSet(("motor_encoder", "load_accel", "load_gyro"))),
    "mounted": NoiseSpec(accel_radius=0.25, gravity_angle=-0.5),  # compensated by the caller
}


def rotary_design(key: str) -> Design:
    return Design(JOINT, Controller(SEFF_SPRING, JOINT.k, P=0.0, D=0.0, u_max=50.0),
                  ROTARY[key])


@pytest.fixture(scope="module")
def rotary_folders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = {}
    for key in ROTARY:
        folder = tmp_path_factory.mktemp(f"rotary_{key}")
        emit.write_generated(folder, emit.step_designs(rotary_design(key))[:1])
        out[key] = folder
    return out


@pytest.mark.parametrize("suffix", ["", "_f32"])
@pytest.mark.parametrize("key", sorted(ROTARY))
def test_the_sensors_of_issue_28_have_their_c(rotary_folders: dict[str, Path], key: str,
                                              suffix: str) -> None:
    """The load gyroscope and an accelerometer at a radius (compensated by the caller) on a
    rotary joint: the header documents their entries of y in the joint's units (the
    header's names are the package's, as for every joint: xdot_l_gyro [rad/s]; a_t in
    m/s^2, a linear acceleration on any joint), the self-test passes, and 200 ticks from
    the same state give the reference's status, u, x_post and next state within the
    rigorous bound of the C type."""
    d = baked.seff_step(rotary_design(key))
    h = (rotary_folders[key] / f"seff_spring{suffix}_api.h").read_text()
    doc = h.split("Units (SI)")[1].split("r[")[0]
    assert ("xdot_l_gyro [rad/s]" in doc) if key == "gyro" else ("a_t [m/s^2]" in doc), doc
    c = cbuild.load_step("seff_spring" + suffix, generated_dir=rotary_folders[key])
    f32 = suffix == "_f32"
    assert c.n_y == d.n_y and c.self_test() == OK
    ref = ReferenceStep(d)
    K = _as_seen(ref.all_gains((JOINT.k, 0.0, 0.0)), f32)
    rng = np.random.default_rng(28)
    scale = np.array([0.1, 1e-3, 0.1, 1e-3, 5.0])
    for _ in range(200):
        x = _as_seen(scale * rng.standard_normal(d.n), f32)
        y = _as_seen(d.C @ x + d.gate.bound * rng.uniform(-0.9, 0.9, d.n_y), f32)
        assert c.reset(x) == OK and ref.reset(x) == OK
        sc, uc, xc = c.step(y, K, 40.0)
        sr, ur, xr = ref.step(y, K, 40.0)
        assert sc == sr, (sc, sr)
        b = step_error_bound(d, x, y, K[: d.n], xr, float(-(K[: d.n] @ xr)),
                             unit=U_F32 if f32 else U_F64)
        assert abs(uc - ur) <= b.u and np.all(np.abs(xc - xr) <= b.x_post)
        assert np.all(np.abs(c.state() - ref.state()) <= b.x_pred)


@pytest.mark.embedded
@pytest.mark.parametrize("key", sorted(ROTARY))
def test_the_sensors_of_issue_28_run_on_the_emulated_m4f(key: str) -> None:
    """The example firmware built on the rotary joint's design of each set (y[3] with the
    gyroscope, a_t of the mounted accelerometer) in closed loop with the simulated joint:
    every tick OK, bit for bit the host's float32 step."""
    from sea_codegen.sim.run import Scenario, simulate

    d, sc = rotary_design(key), Scenario(duration=0.3)
    fw, host = simulate(d, sc, backend="qemu"), simulate(d, sc, backend="c32")
    assert len(fw.u) == 300 and np.all(fw.status == OK)
    assert fw.outputs == host.outputs and len(fw.outputs) == (3 if key == "gyro" else 2)
    assert np.array_equal(fw.u, host.u) and np.max(np.abs(host.u)) > 0.1


def test_a_linearised_mount_is_refused() -> None:
    """An accelerometer at a radius linearised about an operating angle (its row has a term
    in the absolute link angle: no exact _shift or _start) is refused by the generator,
    saying why and what to do; compensated, the same mount renders."""
    from sea_codegen.errors import BuildError

    lin = Design(JOINT, estimator=NoiseSpec(accel_radius=0.25, gravity_angle=-0.5,
                                            operating_angle=-1.5))
    assert not emit.c_generated(lin.estimator.sensors)
    assert emit.c_generated(ROTARY["mounted"].sensors)
    assert all(emit.c_generated(SensorSet(s)) for s in SETS.values())
    with pytest.raises(BuildError, match=r"linearised about an operating angle .*drop "
                       r"operating_angle .*\(simulate --backend numpy\)"):
        emit.check_renderable(baked.seff_step(lin))


def test_simulate_runs_a_linearised_mount_on_the_reference_with_a_note(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`simulate --design` picks the generated C for the compensated mount and the NumPy
    reference, with a one-line note saying why, for the linearised one."""
    import argparse

    from sea_codegen import designfile
    from sea_codegen.cli.simulate import default_backend

    picked = {}
    for name, noise in (("mounted", ROTARY["mounted"]),
                        ("linearised", NoiseSpec(accel_radius=0.25, gravity_angle=-0.5,
                                                 operating_angle=-1.5))):
        path = designfile.save(Design(JOINT, estimator=noise), tmp_path / f"{name}.toml")
        args = argparse.Namespace(backend=None, sensors=None, sec7=False, design=path)
        picked[name] = default_backend(args)
    assert picked == {"mounted": "c", "linearised": "numpy"}
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "linearised about an operating angle is not generated" in err[0]
