"""An orientation learned as unit quaternions, reproduced, joined with another.

Run: ``python examples/orientation.py --out orientation.png``
"""

import numpy as np

import dmpplus
from _common import output, plt, save
from dmpplus import quaternion

out = output(__doc__, "orientation.png")
t = np.linspace(0.0, 1.0, 101)
# a tool turning by up to ~90 degrees about a moving axis (rotation vector r, q = exp(r / 2))
r = np.c_[1.2 * np.sin(np.pi * t), 0.8 * t, 0.4 * t**2]
q = quaternion.exp(r / 2.0)

m = dmpplus.QuaternionDMPPlus(n_kernels=10).fit(t, q)
back = dmpplus.QuaternionDMPPlus(n_kernels=10).fit(t, q[::-1])  # the way back
there_and_back = dmpplus.join(m, back)
angle = 2 * np.arccos(np.clip(np.abs(np.sum(q * m.rollout(), axis=1)), 0, 1))
print(f"largest orientation error {np.degrees(angle.max()):.3f} degrees")

fig, (ax, aj) = plt.subplots(1, 2, figsize=(10, 4))
for i, name in enumerate("wxyz"):
    ax.plot(t, q[:, i], "k", lw=4, alpha=0.2)
    ax.plot(t, m.rollout()[:, i], label=name)
ax.set(xlabel="time, s", title="demonstration (grey) and reproduction")
ax.legend()
j = there_and_back.rollout()
for i, name in enumerate("wxyz"):
    aj.plot(np.arange(len(j)) * t[1], j[:, i], label=name)
aj.set(xlabel="time, s", title="joined with its reverse: there and back")
aj.legend()
save(fig, out)
