"""The generated C as a firmware build sees it (issue 29): only what the firmware needs
(``emit.firmware_only``: no dead exports, each ``.c`` includes its header), robust to the
build (a stray ``-Dcasadi_real``, the double and float32 headers in one file), no library
call for the finiteness tests, and clean under a wide warning set on GCC (host and
arm-none-eabi) and clang, C99 and C11."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from sea_codegen.codegen import emit

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
WARNINGS = ["-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Wcast-qual",
            "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wundef", "-Werror"]
"""The warnings a firmware engineer turns on (issue 29 item 5), all as errors."""
ARM = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
CLANG_ARM = ["--target=thumbv7em-none-eabihf", *ARM[:1], *ARM[2:],
             "-isystem", "/usr/lib/arm-none-eabi/include"]
"""clang for the Cortex-M4F, with newlib's headers (Debian libnewlib-arm-none-eabi)."""
SOURCES = sorted(GENERATED.glob("*.c"))
STEPS = ("seff_spring", "seff_voigt", "bic")


def _need(tool: str) -> None:
    if shutil.which(tool) is None:
        pytest.skip(f"{tool} is not installed (firmware/install-toolchain.sh installs it)")


def _compile(cc: list[str], src: Path, obj: Path, *flags: str) -> None:
    r = subprocess.run([*cc, *flags, "-I", str(src.parent), "-c", str(src), "-o", str(obj)],
                       capture_output=True, text=True)
    assert r.returncode == 0, f"{' '.join(cc)} {' '.join(flags)} {src.name}:\n{r.stderr}"


COMPILERS = {"gcc": ["gcc"], "clang": ["clang"], "arm-none-eabi-gcc": ["arm-none-eabi-gcc", *ARM],
             "clang-arm": ["clang", *CLANG_ARM]}


@pytest.mark.parametrize("std", ["c99", "c11"])
@pytest.mark.parametrize("compiler", sorted(COMPILERS))
def test_wide_warnings_as_errors(compiler: str, std: str, tmp_path: Path) -> None:
    cc = COMPILERS[compiler]
    _need(cc[0])
    for src in SOURCES:
        for opt in ("-O0", "-O2"):
            _compile(cc, src, tmp_path / "a.o", f"-std={std}", opt, *WARNINGS)


def test_the_warning_test_can_fail(tmp_path: Path) -> None:
    """A file as CasADi wrote it (no own header, exported metadata) fails the set."""
    src = tmp_path / "x.c"
    src.write_text("int x_n_in(void) { return 1; }\n")
    r = subprocess.run(["gcc", *WARNINGS, "-c", str(src), "-o", str(tmp_path / "x.o")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "missing-prototypes" in r.stderr


def _symbols(obj: Path, *which: str) -> set[str]:
    out = subprocess.run(["nm", *which, str(obj)], capture_output=True, text=True,
                         check=True).stdout
    return {ln.split()[-1] for ln in out.splitlines() if ln.strip()}


@pytest.mark.parametrize("name", [f"{s}{v}" for s in STEPS for v in ("", "_f32")])
def test_the_casadi_file_exports_what_the_api_calls_and_nothing_else(
        name: str, tmp_path: Path) -> None:
    _compile(["gcc", "-O2"], GENERATED / f"{name}.c", tmp_path / "c.o")
    _compile(["gcc", "-O2"], GENERATED / f"{name}_api.c", tmp_path / "api.o")
    exported = _symbols(tmp_path / "c.o", "-g", "--defined-only")
    called = _symbols(tmp_path / "api.o", "--undefined-only")
    assert exported == {f"{name}_gains_eval", f"{name}_ref_gains_eval"} == called & exported
    c = (GENERATED / f"{name}.c").read_text(encoding="utf-8")
    assert f'#include "{name}.h"' in c
    assert f'#include "{name}.h"' in (GENERATED / f"{name}_api.c").read_text(encoding="utf-8")


def test_no_generated_file_names_casadi_real() -> None:
    for path in sorted(GENERATED.iterdir()):
        text = path.read_text(encoding="utf-8")
        assert "casadi_real" not in text and "casadi_int" not in text, path.name


def test_a_stray_casadi_real_define_changes_nothing(tmp_path: Path) -> None:
    """``-Dcasadi_real=double`` (a project-wide define for another CasADi export) leaves the
    float32 step float32: the same object code, no double-precision helper."""
    _need("arm-none-eabi-gcc")
    for src in sorted(GENERATED.glob("*_f32*.c")):
        plain, stray = tmp_path / "plain.o", tmp_path / "stray.o"
        _compile(["arm-none-eabi-gcc", *ARM, "-O2"], src, plain)
        _compile(["arm-none-eabi-gcc", *ARM, "-O2"], src, stray, "-Dcasadi_real=double",
                 "-Dcasadi_int=long")
        dis = [subprocess.run(["arm-none-eabi-objdump", "-d", str(o)], capture_output=True,
                              text=True, check=True).stdout.split("\n", 3)[-1]
               for o in (plain, stray)]
        assert dis[0] == dis[1], src.name
        assert not [s for s in _symbols(stray, "--undefined-only") if "aeabi_d" in s]


def test_double_and_float32_headers_in_one_file(tmp_path: Path) -> None:
    """Every generated header in one translation unit, in either order, then a call of the
    float32 gain function with float arrays: -Werror with the wide set."""
    headers = sorted(p.name for p in GENERATED.glob("*.h"))
    for order in (headers, headers[::-1]):
        src = tmp_path / "all.c"
        src.write_text("".join(f'#include "{h}"\n' for h in order) + (
            "float f(const float *t);\n"
            "float f(const float *t) {\n"
            "    float K[5];\n    const float *arg[1];\n    float *res[1];\n"
            "    arg[0] = t;\n    res[0] = K;\n"
            "    (void)seff_spring_f32_gains_eval(arg, res, 0, 0, 0);\n    return K[0];\n}\n"))
        _compile(["gcc", "-std=c99", "-I", str(GENERATED)], src, tmp_path / "all.o",
                 *WARNINGS)


def test_firmware_only_refuses_what_it_does_not_know() -> None:
    variant = emit.Variant("_f32", "float")
    casadi = ("/* This file was automatically generated by CasADi 3.7.2. */\n"
              "/* f_eval:(x)->(y) */\n"
              "static int casadi_f0(const casadi_real** arg, casadi_real** res, "
              "casadi_int* iw, casadi_real* w, int mem) {\n  res[0][0]=casadi_log1p(arg[0][0]);\n"
              "  return 0;\n}\n"
              "CASADI_SYMBOL_EXPORT int f_eval(const casadi_real** arg, casadi_real** res, "
              "casadi_int* iw, casadi_real* w, int mem){\n"
              "  return casadi_f0(arg, res, iw, w, mem);\n}\n")
    with pytest.raises(RuntimeError, match="f_eval calls a CasADi helper"):
        emit.firmware_only(casadi, "f", variant)
    c, h = emit.firmware_only(casadi.replace("casadi_log1p(arg[0][0])", "casadi_sq(a1)"),
                              "f", variant)
    assert "res[0][0]=(a1*a1);" in c and re.search(r"^int f_eval\(const float\*\* arg", c, re.M)
    assert "#ifndef F_H" in h and "int f_eval(const float** arg" in h
    with pytest.raises(RuntimeError, match="casadi_f0 is not the body of f_eval"):
        emit.firmware_only(casadi.replace("CASADI_SYMBOL_EXPORT", "static"), "f", variant)
    with pytest.raises(RuntimeError, match="not recognised"):
        emit.firmware_only(casadi.split("/* f_eval")[0], "f", variant)


def test_a_rotary_joints_headers_speak_its_units(tmp_path: Path) -> None:
    """A rotary joint's generated C: the documentation's units are the joint's (rad, N m,
    N m/rad), the actuator macros name them, sea_design.h carries the drive's ratio; the
    same numbers as a linear actuator give the linear text and another design hash; and the
    joint's headers compile with the wide warnings."""
    from sea_codegen.codegen import identity
    from sea_codegen.design import Controller, Design
    from sea_codegen.params import SeaParams

    joint = SeaParams.from_toml(ROOT / "examples" / "my_joint.toml")
    ctrl = Controller("seff-spring", k_des=joint.k, P=-700.0, D=105.0)
    design = Design(joint, ctrl)
    linear = Design(SeaParams(**joint.as_dict()),  # the drive's limit: sea_design.h needs one
                    dataclasses.replace(ctrl, u_max=design.require_controller().u_max))
    steps = emit.step_designs(design)
    emit.write_generated(tmp_path, steps, design=design)
    h = (tmp_path / "seff_spring_f32_api.h").read_text(encoding="utf-8")
    for text in ("{ x_m_enc [rad] motor encoder, a_l [rad/s^2] load accelerometer }",
                 "{ x_lr [rad], xdot_lr [rad/s], xddot_lr [rad/s^2] }",
                 "{ k_des [N m/rad], P [N m/rad], D [N m s/rad] }",
                 "units N m/(unit of x_e, r)", "u           motor force to apply [N m]",
                 "units rad/s, rad, rad/s, rad, N m", "-f_ext = J_l xddot_l + b_l xdot_l",
                 "Baked in: the actuator  J_m = 0.51904,",
                 "#define SEFF_SPRING_F32_J_M_KGM2 0.51904f",
                 "#define SEFF_SPRING_F32_K_NM_PER_RAD 2300.0f"):
        assert text in h, text
    assert "N/m" not in h and "[m]" not in h and "_KG " not in h
    c = (tmp_path / "bic_api.c").read_text(encoding="utf-8")
    assert "The state re-based by c [rad]" in c  # (the tuning checks name no unit now)
    sea = (tmp_path / "sea_design.h").read_text(encoding="utf-8")
    assert "#define SEA_DESIGN_GEAR_RATIO 80.0f" in sea
    assert "#define SEA_DESIGN_EFFICIENCY 1.0f" in sea and "72.48f" in sea
    flat = emit.render(emit.step_designs(linear)[0])["seff_spring_f32_api.h"]
    assert "{ x_m_enc [m] motor encoder, a_l [m/s^2] load accelerometer }" in flat
    assert "GEAR_RATIO" not in emit.design_header(linear)
    assert identity.design_hash(steps[0]) != identity.design_hash(emit.step_designs(linear)[0])
    _need("gcc")
    for name in ("seff_spring_f32_api.c", "bic_f32_api.c"):
        _compile(["gcc", "-std=c99"], tmp_path / name, tmp_path / (name + ".o"), *WARNINGS)


def test_write_generated_never_replaces_a_users_file(tmp_path: Path) -> None:
    """A file of a name write_generated writes that it did not write (a user's
    sea_design.h; no generator banner on its first line) is refused with OverwriteError
    before anything is written; a generated file of before is replaced, and a file of
    another name is left alone."""
    from sea_codegen.design import Controller, Design
    from sea_codegen.errors import OverwriteError
    from sea_codegen.params import SeaParams

    design = Design(SeaParams.preset("simulation"),
                    Controller("seff-spring", 7716.0, P=4000.0, D=60.0, u_max=50.0))
    steps = emit.step_designs(design)[:1]
    mine = tmp_path / "sea_design.h"
    mine.write_text("/* my own */\n", encoding="utf-8")
    (tmp_path / "notes.h").write_text("/* notes */\n", encoding="utf-8")
    with pytest.raises(OverwriteError, match=r"sea_design\.h exists and was not written"):
        emit.write_generated(tmp_path, steps, design=design)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.h", "sea_design.h"]
    assert mine.read_text(encoding="utf-8") == "/* my own */\n"
    mine.write_text(f"/* Generated by {emit.GENERATOR} of before */\n", encoding="utf-8")
    written = emit.write_generated(tmp_path, steps, design=design)
    assert mine in written and "of before" not in mine.read_text(encoding="utf-8")
    assert (tmp_path / "notes.h").read_text(encoding="utf-8") == "/* notes */\n"


@pytest.mark.parametrize("compiler", ["arm-none-eabi-gcc", "clang-arm", "gcc", "clang"])
def test_no_library_call(compiler: str, tmp_path: Path) -> None:
    """The float32 files call nothing outside the step's own files, with GCC and clang, on
    the host and for the Cortex-M4F (the finiteness tests are ``x - x == 0``: with newlib,
    clang made ``isfinite`` a call of ``__fpclassifyf``, 22 a tick)."""
    cc = COMPILERS[compiler]
    _need(cc[0])
    nm = "arm-none-eabi-nm" if "arm" in compiler else "nm"
    for src in sorted(GENERATED.glob("*_f32*.c")):
        obj = tmp_path / (src.stem + ".o")
        _compile(cc, src, obj, "-std=c99", "-O2", "-ffp-contract=off")
        out = subprocess.run([nm, "--undefined-only", str(obj)], capture_output=True,
                             text=True, check=True).stdout.split()
        step = src.stem.removesuffix("_api")
        assert [s for s in out if s != "U" and not s.startswith(step)] == [], src.name


@pytest.mark.parametrize("delay", [4e-4, 1e-3])
def test_a_declared_delay_is_in_the_step_and_its_header(delay: float, tmp_path: Path) -> None:
    """Issue 26 item 3: ``generate`` of a design with ``[hardware] delay`` emits the
    delay-aware step (it reads s->u_prev in its tick and time update), says in its header
    what it assumes (``<PREFIX>_DELAY_S``, the timing contract; a force loop and friction
    not modelled; BIC's header that it does not model the delay), and the files compile
    clean under the wide warnings (a whole tick: the force of the tick is unused in the
    time update, cast to void)."""
    from sea_codegen.design import Controller, Design, Hardware
    from sea_codegen.params import SeaParams

    design = Design(SeaParams.preset("simulation"),
                    Controller("seff-spring", 7716.0, P=4000.0, D=60.0, u_max=50.0),
                    hardware=Hardware(delay=delay, force_bandwidth=800.0, coulomb_m=0.3))
    emit.write_generated(tmp_path, emit.step_designs(design), design=design)
    h = (tmp_path / "seff_spring_f32_api.h").read_text(encoding="utf-8")
    # a float literal in the float32 header (a double one would promote the firmware's
    # float arithmetic that uses the macro), a double in the double one
    assert f"#define SEFF_SPRING_F32_DELAY_S {np.float32(delay)!s}f /* [s]" in h
    h64 = (tmp_path / "seff_spring_api.h").read_text(encoding="utf-8")
    assert f"#define SEFF_SPRING_DELAY_S {delay!r} /* [s]" in h64
    for f32 in sorted(tmp_path.glob("*_f32*.h")):  # no macro of a float32 header a double
        doubles = re.findall(r"^#define \w+ \(?(-?[0-9.]+(?:e[-+]?[0-9]+)?)(?![0-9.ef])",
                             f32.read_text(encoding="utf-8"), flags=re.M)
        assert [d for d in doubles if any(c in d for c in ".e")] == [], f32.name
    assert ("next sample (the PWM's preload register" in h) == (delay == 1e-3)
    assert "Not modelled by this step: a 800 Hz force loop, Coulomb friction" in h
    c = (tmp_path / "seff_spring_f32_api.c").read_text(encoding="utf-8")
    assert c.count("s->u_prev;") >= 2  # read by the tick and by the time update
    assert ("(void)u; /* acts from the next tick on" in c) == (delay == 1e-3)
    bic = (tmp_path / "bic_f32_api.h").read_text(encoding="utf-8")
    assert f"Not modelled by this step: a delay of {delay:g} s, a 800 Hz" in bic
    assert "DELAY_S" not in bic
    paper = (GENERATED / "seff_spring_f32_api.h").read_text(encoding="utf-8")
    assert "DELAY_S" not in paper and "Not modelled" not in paper
    _need("gcc")
    for name in ("seff_spring_f32_api.c", "seff_voigt_api.c"):
        _compile(["gcc", "-std=c99"], tmp_path / name, tmp_path / (name + ".o"), *WARNINGS)
    _need("arm-none-eabi-gcc")  # float32-clean on the Cortex-M4F: no call out of the step
    for src in sorted(tmp_path.glob("seff_*_f32*.c")):
        obj = tmp_path / (src.stem + ".m4.o")
        _compile(COMPILERS["arm-none-eabi-gcc"], src, obj, "-std=c99", "-O2",
                 "-ffp-contract=off", *WARNINGS)
        out = subprocess.run(["arm-none-eabi-nm", "--undefined-only", str(obj)],
                             capture_output=True, text=True, check=True).stdout.split()
        step = src.stem.removesuffix("_api")
        assert [s for s in out if s != "U" and not s.startswith(step)] == [], src.name
