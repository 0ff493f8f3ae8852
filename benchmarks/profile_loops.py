"""Where a warm map spends its time, loop by loop of the compiled machine code (Linux ``perf``).

Run: python benchmarks/profile_loops.py "par4 case1" [--tei] [--maps 40] [--share 2]
A child process compiles the map (its own empty cache, so that every compiled function's
address and name are known to it), writes them where ``perf`` looks for the names of JIT code
(``/tmp/perf-<pid>.map``), copies the machine code out, then runs ``--maps`` maps on one thread
while ``perf record`` samples it, and exits only after perf has stopped (so that the samples
are the maps', not the interpreter's exit).  Printed: the share of the samples in each compiled
function, and for each loop of its machine code (a backward jump) with at least ``--share`` % of
the samples: its instructions, whether they are packed (ymm, zmm) or scalar, how many are divisions
or square roots, and its time in a map [ms]; over the iterations it runs (placements x legs or
joints x samples / vector width) that gives a time per iteration to set beside its instructions.
Needs ``perf`` (allowed to sample this user's processes) and ``objdump``.
Numbers from a compile in the sampled process: its heap is larger than a warm command's (the
garbage collector's share is higher), the loops are the same code.
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import gc
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import machine

ROOT = Path(__file__).resolve().parent


def compiled_functions() -> dict[int, str]:
    """Start address -> qualified name of every function numba compiled in this process."""
    from numba.core.registry import CPUDispatcher

    names: dict[int, str] = {}
    for obj in gc.get_objects():
        if not isinstance(obj, CPUDispatcher):
            continue
        for cres in obj.overloads.values():
            lib = cres.library
            for f in lib._final_module.functions:
                if f.is_declaration:
                    continue
                addr = lib.get_pointer_to_function(f.name)
                if addr:
                    names[addr] = demangled(f.name)
    return names


def demangled(name: str) -> str:
    """The dotted Python name in numba's mangled symbol ``_ZN<len><part>...`` (else ``name``)."""
    parts, rest = [], name.removeprefix("_ZN")
    while m := re.match(r"(\d+)", rest):
        size = int(m.group(1))
        parts.append(rest[m.end():m.end() + size])
        rest = rest[m.end() + size:]
    return ".".join(parts).replace("_3clocals_3e", "<locals>").replace("_3clambda_3e", "<lambda>") or name


def child(spec: tuple, tei: bool, maps: int) -> None:
    """Compile and warm the map ``spec`` (an entry of bench_speed.MAPS), publish the code, wait
    for "go", run ``maps`` maps."""
    from taskenergy import get_robot, heap, parallel
    from taskenergy.motion import MotionLaw
    from taskenergy.sweep import energy_map
    from taskenergy.tasks import SegmentTask

    heap.keep_freed()
    parallel.set_threads(1)
    robot_name, kw, grid, n = spec
    kw = dict(kw)
    task = SegmentTask(law=MotionLaw(**kw.pop("law", {})), n_samples=n, **kw)
    robot = get_robot(robot_name)
    extra = {"energy": False, "tei": True} if tei else {}
    energy_map(robot, task, **grid, **extra)
    names = compiled_functions()
    starts = sorted(names)
    out = Path(sys.argv[sys.argv.index("--code") + 1])
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for a, b in zip(starts, starts[1:] + [starts[-1] + 4096]):
            size = min(b - a, 1 << 18)  # the last function of a region: up to 256 KiB
            fh.write(f"{a:x} {size:x} {names[a]}\n")
            (out / f"{a:x}.bin").write_bytes(ctypes.string_at(a, size))
    print("ready", os.getpid(), flush=True)
    sys.stdin.readline()
    t0 = time.perf_counter()
    for _ in range(maps):
        energy_map(robot, task, **grid, **extra)
    print(f"{(time.perf_counter() - t0) / maps:.6f}", flush=True)
    sys.stdin.readline()  # exit once perf has stopped


def disassembly(path: Path, base: int, size: int) -> list[tuple[int, str]]:
    """(address, instruction) of the machine code in ``path`` loaded at ``base``."""
    text = subprocess.run(
        ["objdump", "-D", "-b", "binary", "-mi386:x86-64", f"--adjust-vma={base:#x}",
         f"--stop-address={base + size:#x}", str(path)],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    rows = []
    for line in text.splitlines():  # "address:<tab>bytes<tab>instruction"; long ones go on without it
        parts = line.split("\t")
        if len(parts) >= 3 and parts[0].strip().endswith(":") and parts[2].strip():
            rows.append((int(parts[0].strip()[:-1], 16), " ".join(parts[2].split())))
    return rows


def loops(code: list[tuple[int, str]]) -> list[tuple[int, int]]:
    """(first, last address) of each backward jump's body."""
    out = []
    for addr, ins in code:
        m = re.match(r"j\w+\s+0x([0-9a-f]+)$", ins)
        if m and int(m.group(1), 16) <= addr:
            out.append((int(m.group(1), 16), addr))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sys.path.insert(0, str(ROOT))
    from bench_speed import MAPS

    ap.add_argument("map", choices=sorted(MAPS), help="a map of bench_speed.MAPS")
    ap.add_argument("--tei", action="store_true", help="the TEI map instead of the energy map")
    ap.add_argument("--maps", type=int, default=40, help="maps sampled, >= 1")
    ap.add_argument("--share", type=float, default=2.0, help="least share of the samples [%%] of a loop shown, 0 .. 100")
    args, _ = ap.parse_known_args()
    if args.maps < 1:
        ap.error("--maps: at least 1")
    if not 0.0 <= args.share <= 100.0:  # False for NaN too
        ap.error(f"--share {args.share}: allowed 0 .. 100 [%]")
    if "--child" in sys.argv:
        return child(MAPS[args.map], args.tei, args.maps)
    missing = [tool for tool in ("perf", "objdump") if shutil.which(tool) is None]
    if missing:
        ap.error(f"needs {' and '.join(missing)} on the PATH")
    code_dir = Path(tempfile.mkdtemp())
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp())
    cmd = [sys.executable, __file__, args.map, "--child", "--code", str(code_dir), "--maps", str(args.maps)]
    proc = subprocess.Popen(cmd + (["--tei"] if args.tei else []), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True, env=env)  # fmt: skip
    pid = int(proc.stdout.readline().split()[1])
    data = code_dir / "perf.data"
    rec = subprocess.Popen(["perf", "record", "-q", "-F", "4000", "-o", str(data), "-p", str(pid)],
                           stderr=subprocess.DEVNULL)  # fmt: skip
    time.sleep(0.5)  # perf attached
    proc.stdin.write("go\n")
    proc.stdin.flush()
    per_map = float(proc.stdout.readline())
    rec.send_signal(signal.SIGINT)
    rec.wait()
    proc.communicate("done\n")
    ips = subprocess.run(["perf", "script", "-i", str(data), "-F", "ip"], capture_output=True, text=True).stdout
    count = collections.Counter(int(x, 16) for x in ips.split())
    total = sum(count.values())
    functions = [line.split(maxsplit=2) for line in Path(f"/tmp/perf-{pid}.map").read_text().splitlines()]
    print(f"{machine()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {args.map}"
          f"{' TEI' if args.tei else ''} map, one thread: {per_map * 1e3:.2f} ms a map, {total} samples")  # fmt: skip
    for start, size, name in functions:
        base, size = int(start, 16), int(size, 16)
        code = disassembly(code_dir / f"{start}.bin", base, size)
        hits = sum(count[a] for a, _ in code)
        if hits < total * args.share / 100:
            continue
        print(f"{100 * hits / total:5.1f} %  {name[:110]}")
        for first, last in loops(code):
            body = [ins for a, ins in code if first <= a <= last]
            share = 100 * sum(count[a] for a, _ in code if first <= a <= last) / total
            if share >= args.share and len(body) <= 400:
                slow = sum(1 for ins in body if re.match(r"v?(div|sqrt)[ps]d", ins))
                wide = "ymm" if any("ymm" in i for i in body) else "zmm" if any("zmm" in i for i in body) else "scalar"
                ms = share / 100 * per_map * 1e3
                print(f"        {share:5.1f} %  loop +{first - base:#x}..+{last - base:#x}: {len(body)} instructions"
                      f" ({wide}), {slow} divisions or square roots; {ms:.2f} ms a map")  # fmt: skip
    os.remove(f"/tmp/perf-{pid}.map")


if __name__ == "__main__":
    main()
