"""``vsatctl firmware build``: the AVR build (avr-gcc -mmcu=atmega64 -Os) and its size."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from ..fileio import atomic_path
from .generate import AVR_CFLAGS, AVR_LDFLAGS, generate
from .params import FirmwareLoop
from .toolchain import BudgetError, avr_tools, run

FLASH_BYTES = 64 * 1024  # ATmega64
RAM_BYTES = 4 * 1024
AVR_SOURCES = (
    "main.c",
    "vsat_board.c",
    "vsat_faults.c",
    "vsat_rest.c",
    "vsat_control.c",
    "vsat_scurve.c",
    "vsat_params.c",
    "vsat_kin.c",
    "vsat_proto.c",
    "vsat_uart.c",
    "vsat_tables.c",
)


@dataclass(frozen=True)
class BuildResult:
    elf: Path
    flash_bytes: int  # .text + .data (the initialised data is stored in flash)
    ram_bytes: int  # .data + .bss (static RAM, without the stack)
    flash_pct: float
    ram_pct: float
    flash_budget_bytes: int
    ram_budget_bytes: int
    warnings: int
    mcu: str = "atmega64"

    def to_dict(self) -> dict:
        d = asdict(self)
        d["elf"] = str(self.elf)
        return d


def section_sizes(elf: Path, avr_size: str) -> dict[str, int]:
    """Section sizes in bytes from ``avr-size -A``."""
    out = run([avr_size, "-A", str(elf)], "avr-size")
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def build(
    fl: FirmwareLoop,
    out_dir: str | Path,
    *,
    profile_source: str = "built-in",
    check_budget: bool = True,
) -> BuildResult:
    """Generate the tree into ``out_dir``, compile and link it, measure flash and RAM.

    Raises :class:`BudgetError` when the image exceeds the profile's flash/RAM budget."""
    tools = avr_tools()
    tree = generate(fl, out_dir, profile_source=profile_source)
    out = tree.out_dir
    mcu = ["-mmcu=atmega64", f"-DF_CPU={fl.clock_hz}UL"]
    warnings = 0
    objs = []
    for src in AVR_SOURCES:
        obj = src[:-2] + ".o"
        log = run(
            [tools["avr-gcc"], *mcu, *AVR_CFLAGS, "-c", "-o", obj, src], f"avr-gcc {src}", cwd=out
        )
        warnings += log.count("warning:")
        objs.append(obj)
    # the image and its hex are linked to temporary files and renamed (fileio.atomic_path):
    # an interrupted build leaves the previous vsat.elf/vsat.hex, never a torn one
    with atomic_path(out / "vsat.elf") as elf:
        run([tools["avr-gcc"], *mcu, *AVR_LDFLAGS, "-o", str(elf), *objs], "avr-gcc link", cwd=out)
    with atomic_path(out / "vsat.hex") as hexfile:
        run(
            [tools["avr-objcopy"], "-O", "ihex", "-R", ".eeprom", "vsat.elf", str(hexfile)],
            "avr-objcopy",
            cwd=out,
        )
    s = section_sizes(out / "vsat.elf", tools["avr-size"])
    flash = s.get(".text", 0) + s.get(".data", 0)
    ram = s.get(".data", 0) + s.get(".bss", 0) + s.get(".noinit", 0)
    fw = fl.profile.firmware
    res = BuildResult(
        elf=out / "vsat.elf",
        flash_bytes=flash,
        ram_bytes=ram,
        flash_pct=100.0 * flash / FLASH_BYTES,
        ram_pct=100.0 * ram / RAM_BYTES,
        flash_budget_bytes=fw.flash_budget_bytes,
        ram_budget_bytes=fw.ram_budget_bytes,
        warnings=warnings,
    )
    if check_budget:
        check_budgets(res)
    return res


def check_budgets(res: BuildResult) -> None:
    over = []
    if res.flash_bytes > res.flash_budget_bytes:
        over.append(f"flash {res.flash_bytes} B > budget {res.flash_budget_bytes} B")
    if res.ram_bytes > res.ram_budget_bytes:
        over.append(f"RAM {res.ram_bytes} B > budget {res.ram_budget_bytes} B")
    if over:
        raise BudgetError(
            "firmware over budget: "
            + "; ".join(over)
            + " ([firmware] flash_budget_bytes / ram_budget_bytes of the profile)"
        )
