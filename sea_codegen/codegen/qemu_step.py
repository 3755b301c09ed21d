"""A design's firmware on the emulated Cortex-M4F as a controller step, in closed loop.

:func:`design_firmware` generates the float32 C of a design (with its ``sea_design.h``, so
that free gains are used: ``firmware/example.c`` copies ``SEA_DESIGN_K``) and builds the
example firmware on it (``firmware/build.sh``). :class:`QemuStep` runs that firmware on
QEMU ``mps2-an386`` and offers the interface of the host steps, ``step(y, K, u_max, r)
-> (status, u, x_post)``: each call hands one tick's sensor values to the firmware through
the named pipe ``fw_in.bin`` and reads the tick's record from ``fw_out.bin``
(:func:`sea_codegen.codegen.emulator.run_firmware_closed_loop`'s protocol, with the gains
the firmware writes at start-up read first). ``sea_codegen.sim.run.simulate(...,
backend="qemu")`` closes the loop with it, so the firmware sees exactly the plant, sensors
and noise of a host simulation and the two can be compared tick by tick
(``sea-codegen simulate --backend qemu``).
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import tempfile
import time
from pathlib import Path
from types import TracebackType

import numpy as np
import numpy.typing as npt

from sea_codegen.codegen.emulator import (
    _qemu_cmd,
    build_firmware,
    read_floats,
    toolchain_available,
)
from sea_codegen.design import Design
from sea_codegen.errors import EmulatorError

F32 = npt.NDArray[np.float32]


def firmware_tuning(design: Design) -> list[float]:
    """The tuning vector the firmware's ``<step>_gains`` takes (as ``SEA_DESIGN_TUNING``):
    SEFF ``k_des, P, D`` (Voigt: ``, b_des``); BIC the seven of ``Controller.bic_tuning``."""
    c = design.require_controller()
    if not c.is_seff:
        return [float(v) for v in c.bic_tuning(design.sea)]
    values = [c.k_des, *c.require_tuning()]
    return [float(v) for v in values + ([c.b_des] if c.law.voigt and
                                        c.b_des is not None else [])]


def design_firmware(design: Design, out_dir: Path) -> Path:
    """Generate ``design``'s C into ``out_dir/generated`` and build the example firmware on
    it into ``out_dir/firmware``; return the ELF of the design's controller.

    Raises
    ------
    EmulatorError
        Without the ARM toolchain or QEMU, or when the build fails.
    """
    from sea_codegen.codegen.emit import step_designs, write_generated

    if not toolchain_available():
        raise EmulatorError("arm-none-eabi-gcc / qemu-system-arm missing: `make toolchain` "
                            "(firmware/install-toolchain.sh) installs them")
    gen = out_dir / "generated"
    write_generated(gen, step_designs(design), design=design)
    c = design.require_controller()
    name = c.law.c_prefix
    return build_firmware(out_dir / "firmware", gen)[name]


class QemuStep:
    """The firmware ``elf`` as a step (see the module); use as a context manager.

    Parameters
    ----------
    elf : pathlib.Path
        Built by :func:`design_firmware`.
    tuning : sequence of float
        What the firmware reads at start-up (:func:`firmware_tuning`).
    u_max : float
        Its force limit [N] (the design's; ``inf`` is sent as float32 ``FLT_MAX``).
    n_state, n_gains : int
        The step's state size (0 for BIC) and its gains (feedback and reference).
    n_ticks : int
        Ticks the firmware runs before it exits.
    reference : array_like, optional
        (n_ticks, n_ref) the reference of each tick (written to ``fw_ref.bin``); none: 0.
    workdir : pathlib.Path, optional
        Folder for the pipes (default: a temporary one, removed by :meth:`close`).
    timeout_s : float
        Wall-clock limit of the wait for any one tick [s].
    """

    def __init__(self, elf: Path, tuning: list[float], u_max: float, n_state: int,
                 n_gains: int, n_ticks: int, reference: npt.ArrayLike | None = None,
                 workdir: Path | None = None, timeout_s: float = 60.0) -> None:
        self.n_state, self.n_gains, self.timeout_s = n_state, n_gains, timeout_s
        self._own = workdir is None
        self.workdir = Path(tempfile.mkdtemp(prefix="sea-qemu-")) if workdir is None else workdir
        self.workdir.mkdir(parents=True, exist_ok=True)
        if reference is not None:
            (self.workdir / "fw_ref.bin").write_bytes(np.asarray(reference, "<f4").tobytes())
        fifo_in, fifo_out = self.workdir / "fw_in.bin", self.workdir / "fw_out.bin"
        for f in (fifo_in, fifo_out):
            f.unlink(missing_ok=True)
            os.mkfifo(f)
        # O_RDWR: the open does not wait for QEMU, and the pipe never reads end-of-file
        self._in = os.open(fifo_in, os.O_RDWR)
        self._out = os.open(fifo_out, os.O_RDWR | os.O_NONBLOCK)
        self._proc = subprocess.Popen(_qemu_cmd(elf), cwd=self.workdir,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        limit = float(min(u_max, float(np.finfo(np.float32).max)))
        tun = np.asarray(tuning, "<f4")
        os.write(self._in, struct.pack("<II", n_ticks, len(tun))
                 + np.array([limit], "<f4").tobytes() + tun.tobytes())
        self.ticks = 0
        self.K: F32 = self._read(4 * n_gains, "its gains")

    def _read(self, n_bytes: int, what: str) -> F32:
        return read_floats(self._out, n_bytes, self._proc, time.monotonic() + self.timeout_s,
                           f"the firmware exited with {{rc}} before {what} (tick "
                           f"{self.ticks})", f"the firmware sent no {what} within "
                           f"{self.timeout_s:g} s (tick {self.ticks})")

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike | None = None, u_max: float = 0.0,
             r: npt.ArrayLike | None = None) -> tuple[int, float, F32]:
        """One tick on the emulated board: ``y`` (the step's N_Y readings: SEFF
        ``design.outputs``, e.g. [x_m_enc [m], a_l] or [x_m_enc, x_l_enc]; BIC [x_m_enc,
        x_l_enc]) in, the tick's (status, u [N], x_post) out. ``K``, ``u_max`` and ``r`` are
        the firmware's own (read at start-up, from ``fw_ref.bin``); accepted for the host
        steps' interface."""
        os.write(self._in, np.asarray(y, "<f4").reshape(-1).tobytes())  # one atomic write
        n = self.n_state
        rec = self._read(4 * (2 + 2 * n), f"the record of tick {self.ticks}")
        self.ticks += 1
        status = int(np.ascontiguousarray(rec[1:2]).view(np.int32)[0])
        return status, float(rec[0]), rec[2:2 + n]

    def close(self) -> None:
        """Stop QEMU (it exits by itself after its ticks) and remove the pipes."""
        if self._proc.poll() is None:
            try:
                self._proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        if self._proc.stderr:
            self._proc.stderr.close()
        for fd in (self._in, self._out):
            os.close(fd)
        if self._own:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> QemuStep:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
