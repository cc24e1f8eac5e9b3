"""Helpers shared by the test modules."""
import subprocess
import sys

# a bed of 60 disks rained into a 40 mm cell: the smallest complete workflow
SMALL = {
    "seed": 3,
    "cell": {"width": 0.04, "height": 0.1},
    "particles": {"count": 60},
    "contact": {"kn": 1e6},
    "time": {"dt_fraction": 0.1},
    "preparation": {"method": "rain", "relax_time": 0.4, "top": 0.2},
    "pulloff": {"velocity": 0.02, "stop_height": 0.012},
    "recording": {"interval": 0.004, "frame_interval": 0.001},
    "checkpoint": {"interval": 1e-6},  # a checkpoint after every sample
}


def intrudem(*args, **kw):
    """Run the `intrudem` command in a subprocess; returns the CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "intrudem.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600, **kw)
