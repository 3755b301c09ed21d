"""Build the example firmware and run it on an emulated Cortex-M4 (QEMU ``mps2-an386``).

The firmware (``firmware/``) runs the float32 generated step in a 1 kHz SysTick interrupt;
on the QEMU board its sensor values come from ``fw_in.bin`` and its outputs go to
``fw_out.bin`` through semihosting (formats in ``firmware/board_qemu.c``). QEMU runs with
``-icount shift=0`` so that virtual time advances with the instructions executed: the tick
interrupt can never overrun, and runs are deterministic.

:func:`run_firmware` replays a recorded sensor sequence; :func:`run_firmware_closed_loop`
closes the loop with a plant simulated on the host: ``fw_in.bin`` and ``fw_out.bin`` are
named pipes, and each tick's sensor values are computed from the force of the tick before.
"""

from __future__ import annotations

import os
import select
import shutil
import struct
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import EmulatorError

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE_DIR = ROOT / "firmware"
CONTROLLERS: tuple[str, ...] = ("seff_spring", "seff_voigt", "bic")
"""Firmware variants built by ``firmware/build.sh`` (one ELF each)."""


def toolchain_available() -> bool:
    """True if arm-none-eabi-gcc and qemu-system-arm are on the PATH."""
    return shutil.which("arm-none-eabi-gcc") is not None and (
        shutil.which("qemu-system-arm") is not None
    )


def build_firmware(out_dir: Path, generated_dir: Path | None = None,
                   fp_contract: str = "off") -> dict[str, Path]:
    """Run ``firmware/build.sh`` into ``out_dir`` on the generated C of ``generated_dir``
    (default the committed ``generated/``, the paper's design; e.g. the folder of
    ``sea-codegen generate --design FILE --out DIR``) with ``-ffp-contract=<fp_contract>``
    (``off``, the default and the host's, or ``fast``); return ``{controller: ELF path}``."""
    extra = [] if generated_dir is None else [str(generated_dir)]
    r = subprocess.run(["bash", str(FIRMWARE_DIR / "build.sh"), str(out_dir), *extra],
                       capture_output=True, text=True,
                       env={**os.environ, "FP_CONTRACT": fp_contract})
    if r.returncode != 0:
        raise EmulatorError(f"firmware build failed:\n{r.stderr.strip()}")
    return {name: out_dir / f"{name}.elf" for name in CONTROLLERS}


@dataclass(frozen=True)
class FirmwareRun:
    """Outputs of one emulated run.

    Attributes
    ----------
    K : numpy.ndarray
        The gains the firmware computed at start-up (float32).
    u : numpy.ndarray
        Motor force per tick [N].
    status : numpy.ndarray
        Status code per tick.
    x_post, x_pred : numpy.ndarray
        Estimate after the measurement update and the state for the next tick (ticks × N;
        empty for BIC).
    """

    K: npt.NDArray[np.float32]
    u: npt.NDArray[np.float32]
    status: npt.NDArray[np.int32]
    x_post: npt.NDArray[np.float32]
    x_pred: npt.NDArray[np.float32]


def _qemu_cmd(elf: Path) -> list[str]:
    """The QEMU command line that runs ``elf`` on ``mps2-an386`` (semihosting, icount)."""
    return ["qemu-system-arm", "-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
            "-monitor", "none", "-serial", "none", "-icount", "shift=0",
            "-semihosting-config", "enable=on,target=native", "-kernel",
            str(Path(elf).resolve())]  # QEMU runs in the work folder: a relative path too


def run_firmware(
    elf: Path,
    y: npt.ArrayLike,
    tuning: npt.ArrayLike,
    u_max: float,
    n_state: int,
    n_gains: int,
    workdir: Path,
    timeout_s: float = 120.0,
) -> FirmwareRun:
    """Run ``elf`` on QEMU ``mps2-an386`` with the sensor sequence ``y`` (ticks × N_Y).

    Parameters
    ----------
    elf : pathlib.Path
        Firmware image from :func:`build_firmware`.
    y : array_like
        Sensor values per tick (ticks × N_Y; a flat sequence: pairs): SEFF the design's
        ``outputs`` (the paper's ``[x_m_enc [m], a_l [m/s²]]``), BIC ``[x_m_enc, x_l_enc]``
        [m].
    tuning : array_like
        The tuning the firmware passes to its gain function.
    u_max : float
        Force limit [N].
    n_state, n_gains : int
        Sizes of the step (the output format depends on them).
    workdir : pathlib.Path
        Folder for ``fw_in.bin`` / ``fw_out.bin``.
    timeout_s : float
        Wall-clock limit of the emulator [s].
    """
    _require_qemu()
    ys = np.ascontiguousarray(y, dtype="<f4")
    ys = ys.reshape(-1, 2) if ys.ndim == 1 else ys
    tun = np.asarray(tuning, dtype="<f4").ravel()
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "fw_out.bin").unlink(missing_ok=True)
    with (workdir / "fw_in.bin").open("wb") as fh:
        fh.write(struct.pack("<II", len(ys), len(tun)))
        fh.write(np.array([u_max], "<f4").tobytes() + tun.tobytes() + ys.tobytes())
    try:
        r = subprocess.run(_qemu_cmd(elf), cwd=workdir, capture_output=True, text=True,
                           timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise EmulatorError(f"{elf.name} did not finish within {timeout_s:g} s") from None
    if r.returncode != 0:
        raise EmulatorError(f"{elf.name} exited with {r.returncode}: {r.stderr.strip()}")
    raw = (workdir / "fw_out.bin").read_bytes()
    K = np.frombuffer(raw[: 4 * n_gains], "<f4")
    rec = np.dtype([("u", "<f4"), ("status", "<i4"), ("x_post", "<f4", (n_state,)),
                    ("x_pred", "<f4", (n_state,))])
    body = raw[4 * n_gains:]
    if len(body) != rec.itemsize * len(ys):
        raise EmulatorError(
            f"{elf.name}: expected {len(ys)} ticks of output, got {len(body) / rec.itemsize:g}"
        )
    out = np.frombuffer(body, rec)
    return FirmwareRun(K=K.copy(), u=out["u"].copy(), status=out["status"].copy(),
                       x_post=out["x_post"].copy(), x_pred=out["x_pred"].copy())


def read_floats(fd: int, n_bytes: int, proc: subprocess.Popen[bytes], deadline: float,
                exited: str, late: str) -> npt.NDArray[np.float32]:
    """``n_bytes`` from the non-blocking pipe ``fd`` that the QEMU process ``proc`` writes,
    as little-endian float32. Raises :class:`EmulatorError` with ``exited`` (``{rc}``
    becomes the exit code) and QEMU's stderr when it exits first, or ``late`` when the
    monotonic clock passes ``deadline`` [s]."""
    buf = b""
    while len(buf) < n_bytes:
        left = deadline - time.monotonic()
        ready, _, _ = select.select([fd], [], [], max(0.0, min(left, 0.5)))
        if ready:
            buf += os.read(fd, n_bytes - len(buf))
        elif proc.poll() is not None:
            err = proc.stderr.read().decode() if proc.stderr else ""
            raise EmulatorError(f"{exited.format(rc=proc.returncode)}: {err.strip()}")
        elif left <= 0:
            raise EmulatorError(late)
    return np.frombuffer(buf, "<f4").copy()


def run_firmware_closed_loop(
    elf: Path,
    tuning: npt.ArrayLike,
    u_max: float,
    n_ticks: int,
    record_floats: int,
    plant: Callable[[int, npt.NDArray[np.float32]], npt.ArrayLike],
    y0: npt.ArrayLike,
    workdir: Path,
    timeout_s: float = 120.0,
) -> npt.NDArray[np.float32]:
    """Run ``elf`` on QEMU ``mps2-an386`` in closed loop with a plant simulated here.

    The board of ``firmware/board_qemu.c`` reads ``fw_in.bin`` and writes ``fw_out.bin``;
    both are made named pipes, so the firmware's tick ``i`` blocks in its sensor read until
    this function has written ``y[i]``, which ``plant`` computes from the tick ``i - 1``
    record. The firmware must not write to ``fw_out.bin`` outside its ticks.

    Parameters
    ----------
    elf : pathlib.Path
        A firmware image on the QEMU board (e.g. ``reference_move_seff_spring.elf`` of
        ``firmware/build.sh``).
    tuning : array_like
        The tuning the firmware reads at start-up (``board_init``).
    u_max : float
        Force limit [N] it reads.
    n_ticks : int
        Ticks to run (> 0); the board exits after them.
    record_floats : int
        The 4-byte words the firmware writes per tick (floats; a status is an int32 word,
        returned as its bit pattern: view the column as ``int32``).
    plant : callable
        ``plant(i, rec) -> y``: the sensor values [N_Y] of tick ``i + 1`` from the record of
        tick ``i`` (e.g. its motor force ``rec[0]`` [N]); not called after the last tick.
    y0 : array_like
        The sensor values [N_Y] of tick 0.
    workdir : pathlib.Path
        Folder for the two pipes.
    timeout_s : float
        Wall-clock limit [s] of the whole run, and of the wait for any one tick.

    Returns
    -------
    numpy.ndarray
        (n_ticks, record_floats) float32: every tick's record.

    Raises
    ------
    EmulatorError
        QEMU is missing, exits early or with an error, or a tick does not come in time.
    """
    _require_qemu()
    tun = np.asarray(tuning, dtype="<f4").ravel()
    fd_in, fd_out = _board_pipes(workdir)
    rec_bytes = 4 * record_floats
    out = np.zeros((n_ticks, record_floats), np.float32)
    proc = subprocess.Popen(_qemu_cmd(elf), cwd=workdir, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + timeout_s

    def read_record(i: int) -> npt.NDArray[np.float32]:
        return read_floats(fd_out, rec_bytes, proc, deadline,
                           f"{elf.name} exited with {{rc}} at tick {i} of {n_ticks}",
                           f"{elf.name} did not finish within {timeout_s:g} s (at tick {i} "
                           f"of {n_ticks})")

    try:
        head = struct.pack("<II", n_ticks, len(tun)) + np.array([u_max], "<f4").tobytes()
        os.write(fd_in, head + tun.tobytes())
        _ticks(fd_in, read_record, plant, y0, out)
        _wait_exit(proc, elf, n_ticks, deadline)
    finally:
        _close(proc, fd_in, fd_out)
    return out


def _require_qemu() -> None:
    """An :class:`EmulatorError` saying how to install QEMU where it is missing."""
    if shutil.which("qemu-system-arm") is None:
        raise EmulatorError("qemu-system-arm not found: sudo apt-get install qemu-system-arm "
                            "(or, in the repository, `make toolchain` as root)")


def _close(proc: subprocess.Popen[bytes], fd_in: int, fd_out: int) -> None:
    """QEMU stopped (killed if it still runs), its stderr and the two pipes closed."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    if proc.stderr:
        proc.stderr.close()
    os.close(fd_in)
    os.close(fd_out)


def _ticks(fd_in: int, read_record: Callable[[int], npt.NDArray[np.float32]],
           plant: Callable[[int, npt.NDArray[np.float32]], npt.ArrayLike], y0: npt.ArrayLike,
           out: npt.NDArray[np.float32]) -> None:
    """The closed loop: per tick, the sensor values written (tick 0: ``y0``, then
    ``plant``'s of the last record), the record read into ``out``."""
    n_ticks = len(out)
    y = np.asarray(y0, "<f4").reshape(-1)
    for i in range(n_ticks):
        os.write(fd_in, y.tobytes())  # 8 bytes: one atomic pipe write
        out[i] = read_record(i)
        if i + 1 < n_ticks:
            y = np.asarray(plant(i, out[i]), "<f4").reshape(-1)


def _board_pipes(workdir: Path) -> tuple[int, int]:
    """The board's ``fw_in.bin`` and ``fw_out.bin`` in ``workdir`` made named pipes and
    opened: (the file descriptor to write the inputs to, the one to read the records
    from)."""
    workdir.mkdir(parents=True, exist_ok=True)
    fifo_in, fifo_out = workdir / "fw_in.bin", workdir / "fw_out.bin"
    for f in (fifo_in, fifo_out):
        f.unlink(missing_ok=True)
        os.mkfifo(f)
    # O_RDWR: the open does not wait for QEMU, and the pipe never reads end-of-file
    return os.open(fifo_in, os.O_RDWR), os.open(fifo_out, os.O_RDWR | os.O_NONBLOCK)


def _wait_exit(proc: subprocess.Popen[bytes], elf: Path, n_ticks: int,
               deadline: float) -> None:
    """Wait for QEMU to exit after the firmware's ``n_ticks`` ticks, by ``deadline``
    (``time.monotonic``); an :class:`EmulatorError` if it does not, or exits with an
    error."""
    try:
        rc = proc.wait(timeout=max(1.0, deadline - time.monotonic()))
    except subprocess.TimeoutExpired:
        raise EmulatorError(f"{elf.name} did not exit after its {n_ticks} ticks") from None
    if rc != 0:
        err = proc.stderr.read().decode() if proc.stderr else ""
        raise EmulatorError(f"{elf.name} exited with {rc}: {err.strip()}")


DOUBLE_HELPERS_PREFIX = "__aeabi_d"
DOUBLE_LIBM: frozenset[str] = frozenset(
    "sin cos tan asin acos atan atan2 sinh cosh tanh exp exp2 expm1 log log2 log10 log1p "
    "pow sqrt cbrt hypot fabs floor ceil round trunc fmod fmin fmax fma ldexp frexp modf "
    "__ieee754_sqrt __ieee754_pow __ieee754_exp __ieee754_log".split()
)
"""Double-precision libm routines (their float versions carry an ``f`` suffix)."""


def double_precision_symbols(elf: Path) -> list[str]:
    """Symbols of ``elf`` that are double-precision helpers or libm routines."""
    r = subprocess.run(["arm-none-eabi-nm", "--defined-only", str(elf)], capture_output=True,
                       text=True, check=True)
    names = [ln.split()[-1] for ln in r.stdout.splitlines() if ln.strip()]
    r2 = subprocess.run(["arm-none-eabi-nm", "-u", str(elf)], capture_output=True, text=True,
                        check=True)
    names += [ln.split()[-1] for ln in r2.stdout.splitlines() if ln.strip()]
    return sorted({n for n in names if n.startswith(DOUBLE_HELPERS_PREFIX) or n in DOUBLE_LIBM})
