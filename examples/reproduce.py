"""Learn a 2-D movement, reproduce it, and adapt it: slower, and towards a new goal.

Run: ``python examples/reproduce.py --out reproduce.png``
"""

import numpy as np

import dmpplus
from _common import output, plt, save

out = output(__doc__, "reproduce.png")
t = np.linspace(0.0, 1.0, 201)
y = np.c_[np.sin(np.pi * t) + 0.3 * t, t**2 * np.cos(3 * t)]  # moving at both ends

m = dmpplus.DMPPlus(n_kernels=15).fit(t, y)
same = m.simulate()
slower = m.simulate(tau=2.0)
elsewhere = m.rollout(goal=m.goal_ + [0.3, -0.4])
print(f"reproduction MSE {dmpplus.mse(y, same.y):.2e}")

fig, (ax, av) = plt.subplots(1, 2, figsize=(10, 4))
ax.plot(*y.T, "k", lw=4, alpha=0.3, label="demonstration")
ax.plot(*same.y.T, label="reproduction")
ax.plot(*elsewhere.T, label="new goal")
ax.plot(*(m.goal_ + [0.3, -0.4]), "o", color="C1")
ax.set(xlabel="x", ylabel="y", title="DMP+ (linear decay), 15 kernels")
ax.legend()
av.plot(same.t, np.linalg.norm(same.yd, axis=1), label="tau = 1")
av.plot(slower.t, np.linalg.norm(slower.yd, axis=1), label="tau = 2 (twice as long)")
av.set(xlabel="time, s", ylabel="speed", title="temporal scaling")
av.legend()
save(fig, out)
