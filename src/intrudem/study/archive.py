"""What a sweep's statistics need of each finished member, without its run files
(docs/ensembles.md): the configuration, the report's summary.json and the drag-force
series, a few hundred kB a member against hundreds of MB of frames. A study whose members
run at different times or on different machines keeps its finished members in such an
archive (in git, say), and `intrudem ensemble` and the stiffness study read it as they
read the sweep itself.

    ARCHIVE/sweep.json                  the sweep's manifest, as in the sweep's folder
    ARCHIVE/MEMBER/config.toml          the member's configuration
    ARCHIVE/MEMBER/report/summary.json  its report's numbers
    ARCHIVE/MEMBER/timeseries.nc        time [s], step, intruder_height [m], drag_force
                                        [N/m]; attributes: the run's wall times
                                        (wall_time_* [s], summed over its resumed
                                        segments), the bed's filling wall time
                                        (bed_wall_time [s]); source: the
                                        member's folder (MEMBER)
    An archive names the member's folder and run file relative to the sweep's folder
    (MEMBER, MEMBER/run.h5 in the summary): it travels between machines, and into a
    repository, without the paths of the one that ran the sweep.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..errors import IntrudemError
from ..config.sweep import MANIFEST, from_manifest, same_members
from ..io.files import replacing
from .members import SERIES, read_members

_RUN = "{}/run.h5"  # a member's run file, relative to its sweep's folder


def archived(out: Path) -> set[str]:
    """The members in the archive OUT: those whose summary is there (it is copied last)."""
    return {p.parent.parent.name for p in Path(out).glob("*/report/summary.json")}


def archive(folder: Path, out: Path, only: list[str] | None = None
            ) -> tuple[list[str], list[str], list[str], list[str]]:
    """Copy into OUT what `read_members` needs of every finished member of the sweep in
    FOLDER. Members already in OUT are left as they are (bit-identical runs give the same
    files); OUT holding another sweep is refused before anything is written. Returns
    (members archived now, members already there, members not finished here but archived
    from elsewhere, members not finished). only: shell-style patterns of the members the
    archive keeps (the others of FOLDER are not part of the study it holds: its manifest
    lists these alone); None: all."""
    folder, out = Path(folder), Path(out)
    if not (folder / MANIFEST).is_file():
        raise IntrudemError(f"{folder}: not a sweep's folder (no {MANIFEST})")
    sweep = from_manifest(folder).select(only)
    if (out / MANIFEST).is_file() and not same_members(from_manifest(out), sweep):
        raise IntrudemError(f"{out} archives another sweep (its members differ); give "
                            "another --out")
    done, waiting, _ = read_members(folder)
    names = {m.name for m in sweep.members}
    done, waiting = [m for m in done if m.name in names], [w for w in waiting if w in names]
    out.mkdir(parents=True, exist_ok=True)
    if not (out / MANIFEST).is_file() and only:
        with replacing(out / MANIFEST) as tmp:
            tmp.write_text(json.dumps(sweep.manifest(), indent=1))
    elif not (out / MANIFEST).is_file():
        shutil.copyfile(folder / MANIFEST, out / MANIFEST)
    new, kept, have = [], [], archived(out)
    for m in done:
        target = out / m.name
        if m.name in have:
            kept.append(m.name)
            continue
        (target / "report").mkdir(parents=True, exist_ok=True)
        src = folder / m.name
        ts = m.series.copy()  # read by read_members
        ts.attrs.update(units="wall times in s", source=m.name)
        shutil.copyfile(src / "config.toml", target / "config.toml")
        with replacing(target / SERIES) as tmp:
            ts.to_netcdf(tmp, engine="h5netcdf",
                         encoding={c: {"zlib": True} for c in ts.data_vars})
        # the summary last: a member counts as archived once its summary is there
        summary = json.loads((src / "report" / "summary.json").read_text())
        summary.get("run", {})["path"] = _RUN.format(m.name)
        with replacing(target / "report" / "summary.json") as tmp:
            tmp.write_text(json.dumps(summary, indent=1))
        new.append(m.name)
    return (new, kept, [w for w in waiting if w in have],
            [w for w in waiting if w not in have])
