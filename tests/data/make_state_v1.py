"""Write tests/data/state_v1.npz: the state() dict of intrudem 0.1 (engine state format 1)
after 400 steps of a small fixed system. Run with PYTHONPATH of intrudem 0.1."""
import sys
import numpy as np
from intrudem import ContactLaw, ConstantVelocity, Particles, Simulation, cell_walls, intruder

def system():
    x = np.linspace(0.004, 0.036, 9)
    pos = np.array([(xi, 0.003 + 0.0031 * k + 0.0002 * (i % 2)) for k in range(4)
                    for i, xi in enumerate(x)])
    d = np.full(len(pos), 3e-3) * (1 + 0.05 * np.sin(np.arange(len(pos))))
    law = ContactLaw.from_material(young=1e6 / 3e-3)
    walls = cell_walls(0.04, 0.1) + [intruder(0.02, 0.02)]
    return Simulation(Particles(pos, d), walls, law, dt_fraction=0.1,
                      motions={"intruder": ConstantVelocity((0.02, 0.02), (0.0, 0.05))})

if __name__ == "__main__":
    sim = system()
    sim.run(400)
    np.savez_compressed(sys.argv[1], **sim.state())
