"""Helpers shared by the benchmark scripts."""
import time


def best(fn, repeat: int) -> float:
    """The shortest of `repeat` wall-clock timings of fn() [s] (the least disturbed)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def fast_bed(path, cfg):
    """The bed of the `fast` preset at `path` (intrudem.io.bed.Bed), prepared there first
    when missing (about 4 minutes here)."""
    from intrudem.io.bed import Bed, save_bed
    from intrudem.scenarios.fill import prepare

    if not path.exists():
        print(f"preparing the fast bed into {path} ...", flush=True)
        path.parent.mkdir(parents=True, exist_ok=True)
        sim, report = prepare(cfg)
        save_bed(path, sim, cfg, report)
    bed = Bed(path)
    bed.check_compatible(cfg)
    return bed


def replace_block(text: str, begin: str, end: str, body: str) -> str:
    """`text` with `body` between the markers `begin` and `end` (appended with them the
    first time): the generated part of a doc page, the rest written by hand."""
    block = f"{begin}\n{body}{end}"
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        return head + block + rest.split(end, 1)[1]
    return text.rstrip() + "\n\n" + block + "\n"
