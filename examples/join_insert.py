"""Join two learned movements, then re-teach a stretch of the result with a new demonstration.

Run: ``python examples/join_insert.py --out join_insert.png``
"""

import numpy as np

import dmpplus
from _common import output, plt, save

out = output(__doc__, "join_insert.png")
t = np.linspace(0.0, 1.0, 101)
first = dmpplus.DMPPlus(10).fit(t, np.c_[t, np.sin(np.pi * t)])
second = dmpplus.DMPPlus(10).fit(t, np.c_[np.sin(np.pi * t / 2), -t])
joined = dmpplus.join(first, second)  # the second starts where the first ends
y = joined.rollout()
print(f"joined: {joined.n_kernels_} kernels, re-learned {joined.relearned_kernels_.tolist()}")

# a new demonstration of the stretch between 0.6 s and 1.2 s, a loop instead of a corner
k_a, k_b = 60, 120
s = np.linspace(0.0, 1.0, 81)[:, None]
loop = (
    y[k_a] + (y[k_b] - y[k_a]) * s + 0.15 * np.c_[np.sin(2 * np.pi * s), 1 - np.cos(2 * np.pi * s)]
)
edited = dmpplus.insert(joined, t[1] * k_a, t[1] * k_b, np.linspace(0.0, 0.8, 81), loop)
print(f"edited: {edited.n_kernels_} kernels, re-learned {len(edited.relearned_kernels_)}")

fig, ax = plt.subplots(figsize=(6, 5))
ax.plot(*y.T, lw=3, alpha=0.5, label=f"join ({joined.n_kernels_} kernels)")
ax.plot(*loop.T, "k:", label="new demonstration of a stretch")
ax.plot(*edited.rollout().T, label=f"insert ({edited.n_kernels_} kernels)")
ax.plot(*y[[k_a, k_b]].T, "ko")
ax.set(xlabel="x", ylabel="y", title="join, then insert")
ax.legend()
save(fig, out)
