"""A real-time control loop with the step-by-step API: 1 kHz, and a push on the way.

The loop integrates at its own period, evaluates the forcing term at its own clock and adds a
coupling term to the acceleration (here a push between 0.3 and 0.35 s, as a person bumping the
arm, or an obstacle's repulsion would be); the attractor brings the movement back to its goal.

Run: ``python examples/realtime_loop.py --out realtime_loop.png``
"""

import numpy as np

import dmpplus
from _common import output, plt, save

out = output(__doc__, "realtime_loop.png")
t = np.linspace(0.0, 1.0, 101)
y = np.c_[np.sin(np.pi * t), t**2]
m = dmpplus.DMPPlus(n_kernels=15).fit(t, y)

h = 0.001  # the loop's period, s
stepper, forcing = m.integrator()
times, path = [0.0], [m.y0_]
for k in range(1500):
    now = k * h
    push = np.array([0.0, -40.0]) if 0.3 <= now < 0.35 else 0.0
    path.append(stepper.step(forcing(now + h), h, coupling=push))  # f at the step's end
    times.append(now + h)
path = np.array(path)
print(f"end {path[-1].round(4)}, goal {m.goal_.round(4)}")

fig, ax = plt.subplots(figsize=(7, 4))
ax.plot(t, y, "k", lw=4, alpha=0.2)
ax.plot(times, path, label=["x", "y"])
ax.axvspan(0.3, 0.35, color="C3", alpha=0.15, label="push")
ax.set(xlabel="time, s", ylabel="position", title="1 kHz loop with Integrator.step")
ax.legend()
save(fig, out)
