"""Surgery on learned DMP+ with linear decay: scaling, joining and insertion.

With a linear phase, a stretch of the movement is a stretch of the phase, so a learned model
can be squeezed into part of the phase interval without changing what it produces
(:func:`scale_left`, :func:`scale_right`). Two models squeezed side by side make one that
performs the first movement and then the second (:func:`join`, Algorithm 3); a model with one
stretch cut out and a new demonstration squeezed into the gap is a partly re-taught model
(:func:`insert`, Algorithm 4). Only the kernels whose support reaches a junction are learned
again, a number that does not grow with the model's size.

**The scaling maps, derived.** ScaleLeft maps the phase ``x`` of the original onto
``x' = 1 - (1 - x) r``, i.e. ``[0, 1]`` onto ``[1 - r, 1]``. Substituting
``x = 1 - (1 - x') / r`` into a local line and a kernel,

.. math::

    w x + b = \\frac{w}{r} x' + \\left(b + w - \\frac{w}{r}\\right), \\qquad
    -\\frac{h}{2} (x - c)^2 = -\\frac{h}{2 r^2} (x' - c')^2

so ``w' = w/r``, ``b' = b + (r - 1) w'``, ``c' = 1 - (1 - c) r``, ``h' = h / r^2`` and the
truncation radius ``theta' = r theta``. ScaleRight maps ``x`` onto ``x' = r x``, ``[0, 1]``
onto ``[0, r]``: ``w' = w/r``, ``b' = b``, ``c' = r c``, ``h' = h / r^2``, ``theta' = r theta``.
Every activation is unchanged (``psi'(x') = psi(x)``), so the forcing term is unchanged to
rounding, including the normalisation of eq. (2) and its epsilon. For the trajectory to be
unchanged in time, the phase must also move ``r`` times as fast: the canonical system becomes
``xd' = -r / T`` (``phase_period_`` ``T / r``), starting at ``x' = 1`` (left) or ``x' = r``
(right).

Corrections to the paper's listings, following that algebra: the bias update of ScaleLeft is
``b'_i = b_i + (r - 1) w'_i`` (the listing's ``b_i = b'_i`` would change the trajectory); the
range ScaleLeft maps onto is ``[1 - r, 1]``, not ``[r, 1]``; and the truncation radii scale
with ``r`` as the standard deviations ``1/sqrt(h)`` do.

**The goal shift of joining.** The first primitive was learned with its own goal ``g_1``; in
the joined model it runs towards ``G = g_2 + g_1 - s_2``. Its target forcing term was
``f_1 = ydd - alpha_z (beta_z (g_1 - y) - yd)``, so to produce the same motion under ``G``
its forcing term must be ``f_1 - alpha_z beta_z delta`` with ``delta = G - g_1 = g_2 - s_2``:
a constant, which is subtracted from every bias of the first part (exact up to the epsilon of
eq. (2): the shift is scaled by ``sum psi / (sum psi + eps)``, 1 to within 2e-8 wherever a
kernel is active). The second part keeps its
forcing term: ``G - y`` there equals ``g_2 - y_2`` of the second model.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from ._validation import as_trajectory, check_n_kernels, check_positive
from .dmp_plus import DMPPlus
from .orientation import CartesianDMPPlus, QuaternionDMPPlus, _ChartPrimitive
from .relearning import (
    DEMONSTRATION_SMOOTHING,
    JOIN_SMOOTHING,
    SMOOTHING,
    fit_through_integrator,
    fit_to_demonstration,
)
from .selection import select_n_kernels

#: Default tolerance for the ends of an inserted segment, as a fraction of the movement's extent.
END_TOLERANCE = 0.10

#: Kernels re-learned around a junction: those whose support, widened by this many kernel
#: spacings, reaches it.
JUNCTION_MARGIN = 0.0

#: A demonstration: times (n,) and positions (n, n_dims).
_Trajectory = tuple[np.ndarray, np.ndarray]

_KERNEL_ARRAYS = ("centers_", "widths_", "radii_", "weights_", "biases_")

#: What join and insert take and give: a position model, or an orientation or pose model.
_Model = TypeVar("_Model", DMPPlus, QuaternionDMPPlus, CartesianDMPPlus)


def scale_left(model: DMPPlus, r: float) -> DMPPlus:
    """Move a model's kernels into the phase interval ``[1 - r, 1]`` (Algorithm 1).

    Parameters
    ----------
    model : DMPPlus
        Fitted, linear decay.
    r : float
        In (0, 1).

    Returns
    -------
    DMPPlus
        A new model producing the same trajectory; ``model`` is untouched.
    """
    _check_linear(model, "model")
    return _scaled_left(model, _check_ratio(r))


def _scaled_left(model: DMPPlus, r: float) -> DMPPlus:
    """The map of :func:`scale_left` for any ``r > 0`` (``r > 1`` stretches the phase)."""
    w = model.weights_ / r
    return _with(
        model,
        centers_=1.0 - (1.0 - model.centers_) * r,
        widths_=model.widths_ / r**2,
        radii_=model.radii_ * r,
        weights_=w,
        biases_=model.biases_ + (r - 1.0) * w,
        phase_period_=model.phase_period_ / r,
        phase_start_=1.0 - (1.0 - model.phase_start_) * r,
    )


def scale_right(model: DMPPlus, r: float) -> DMPPlus:
    """Move a model's kernels into the phase interval ``[0, r]`` (Algorithm 2).

    Parameters
    ----------
    model : DMPPlus
        Fitted, linear decay.
    r : float
        In (0, 1).

    Returns
    -------
    DMPPlus
        A new model producing the same trajectory (its phase starts at ``r``).
    """
    _check_linear(model, "model")
    return _scaled_right(model, _check_ratio(r))


def _scaled_right(model: DMPPlus, r: float) -> DMPPlus:
    """The map of :func:`scale_right` for any ``r > 0``."""
    return _with(
        model,
        centers_=model.centers_ * r,
        widths_=model.widths_ / r**2,
        radii_=model.radii_ * r,
        weights_=model.weights_ / r,
        biases_=model.biases_.copy(),
        phase_period_=model.phase_period_ / r,
        phase_start_=model.phase_start_ * r,
    )


def join(
    first: _Model,
    second: _Model,
    *,
    demonstrations: tuple[tuple[ArrayLike, ArrayLike], tuple[ArrayLike, ArrayLike]] | None = None,
    smoothing: float | None = None,
) -> _Model:
    """One primitive after the other, the second starting at the first's goal (Algorithm 3).

    The joined model runs on ``xd = -1 / (T1 + T2)``, eq. (9): the first model scaled left by
    ``r1 = T1 / (T1 + T2)``, the second scaled right by ``1 - r1``, the first's last kernel
    dropped (it sits on the junction, where the second's first kernel is), the first part's
    biases shifted for the new goal (see the module notes), and only the kernels whose support
    reaches the junction re-learned, by least squares on position through the integrator
    (eq. 10 of :mod:`dmpplus.relearning`) on the two reproductions placed end to end:
    ``floor(2q/p)`` kernels (3 by default) whatever N.

    Given the two demonstrations the models were learned from, the re-learned kernels follow
    them instead (:func:`~dmpplus.relearning.fit_to_demonstration`): the concatenation, the
    second moved by the same offset as the second model (its start onto the first's goal),
    its times offset by the first model's duration, its first sample dropped. Away from the
    junction the joined model still reproduces the two models, so a join from models alone
    cannot be more accurate than their reproductions end to end; with the demonstrations the
    junction can (median MSE against batch learning 0.83 / 0.67 / 0.74 instead of
    1.19 / 1.01 / 0.82 at N = 10 / 20 / 50, see ``docs/dmpplus.md``). Use them when the
    recordings are kept; the result is otherwise the same model (same kernels, same count).

    Parameters
    ----------
    first, second : DMPPlus
        Fitted, linear decay, same gains and dimensions (any sampling steps), each fresh from
        :meth:`DMPPlus.fit`, :func:`join` or :func:`insert` (phase from 1 to 0 over its length).
    demonstrations : ((t1, y1), (t2, y2)), optional
        What ``first`` and ``second`` were learned from: times (n_i,), strictly increasing, any
        spacing, lasting the model's ``duration_``; positions (n_i,) or (n_i, n_dims). Position
        models only.

    smoothing : float, optional
        Weight of the jerk against the position in eq. (10) of :mod:`dmpplus.relearning`. By
        default :data:`~dmpplus.relearning.JOIN_SMOOTHING` for positions (a smoother
        junction), :data:`~dmpplus.relearning.DEMONSTRATION_SMOOTHING` with
        ``demonstrations``, and :data:`~dmpplus.relearning.SMOOTHING` for orientation and
        pose models (learned by least squares on their reproduction, which the heavier
        smoothing made less accurate: join / batch 1.40 / 1.22 / 5.5 instead of 1.26 / 1.11 / 2.6 at
        N = 10 / 20 / 50, UJI writers 1-8).

    Returns
    -------
    DMPPlus
        Goal ``goal_2 + goal_1 - y0_2``; ``relearned_kernels_`` lists the re-learned kernels.
        Orientation models (:class:`QuaternionDMPPlus`, :class:`CartesianDMPPlus`) are joined
        as :mod:`dmpplus.orientation` describes.
    """
    if isinstance(first, _ChartPrimitive):
        if demonstrations is not None:
            raise ValueError(
                "demonstrations: join takes them for position models (DMPPlus) only, "
                f"not {type(first).__name__}"
            )
        return first._joined(second, SMOOTHING if smoothing is None else smoothing)
    _check_linear(first, "first")
    _check_linear(second, "second")
    _check_compatible(first, second)
    demos = None if demonstrations is None else _check_demonstrations(demonstrations, first, second)
    t1, t2 = first.duration_, second.duration_
    r1 = t1 / (t1 + t2)
    delta = second.goal_ - second.y0_
    goal = first.goal_ + delta
    gains = first.gains
    left, right = scale_left(first, r1), scale_right(second, 1.0 - r1)
    junction = 1.0 - r1
    keep = left.centers_ > junction + 1e-12 * max(1.0, junction)
    parts = {
        name: np.concatenate([getattr(right, name), getattr(left, name)[keep]])
        for name in _KERNEL_ARRAYS
    }
    n_right = right.centers_.shape[0]
    parts["biases_"][n_right:] -= gains.alpha_z * gains.beta_z * delta  # the goal shift
    t_first, t_second = first.default_times(), second.default_times()
    t = np.concatenate([t_first, t1 + t_second[1:]])
    y: np.ndarray | _Demonstration
    if demos is None:
        y = np.vstack(
            [first.rollout(t=t_first), second.rollout(t=t_second)[1:] + (goal - second.goal_)]
        )
    else:
        y = _joined_demonstration(first, second, *demos)
    default = JOIN_SMOOTHING if demos is None else DEMONSTRATION_SMOOTHING
    return _relearn(
        first,
        parts,
        t=t,
        y=y,
        goal=goal,
        junctions=(junction,),
        extra={"y0_": first.y0_.copy(), "yd0_": first.yd0_.copy()},
        smoothing=default if smoothing is None else _check_smoothing(smoothing),
    )


class _Demonstration(NamedTuple):
    """What :func:`~dmpplus.relearning.fit_to_demonstration` follows: a curve that is not a
    rollout of the model's other kernels, and one that is (``reference``)."""

    t: np.ndarray  # (n,) from the start, any spacing
    y: np.ndarray  # (n, n_dims)
    reference: tuple[np.ndarray, np.ndarray]  # positions and velocities at t, (n, n_dims) each


def _joined_demonstration(
    first: DMPPlus, second: DMPPlus, one: _Trajectory, two: _Trajectory
) -> _Demonstration:
    """The demonstrations end to end as :func:`join` places the models, and the reference.

    Returns the times (n,) from the start, the positions (n, n_dims) and, at those times,
    the positions and velocities of the two models' reproductions placed the same way (what
    the joined model follows outside its re-learned kernels' support).
    """
    (t1, y1), (t2, y2) = one, two
    s1, s2 = t1 - t1[0], t2 - t2[0]
    offset = first.goal_ - second.y0_  # join moves the second model by this
    t = np.concatenate([s1, first.duration_ + s2[1:]])
    y = np.vstack([y1, y2[1:] + offset])
    a, b = first.simulate(t=s1), second.simulate(t=s2)
    reference = (np.vstack([a.y, b.y[1:] + offset]), np.vstack([a.yd, b.yd[1:]]))
    return _Demonstration(t, y, reference)


def _check_demonstrations(
    demonstrations: Any, first: DMPPlus, second: DMPPlus
) -> tuple[_Trajectory, _Trajectory]:
    """``((t1, y1), (t2, y2))`` as float arrays, each lasting its model's ``duration_``."""
    try:
        pair = tuple(demonstrations)
        valid = len(pair) == 2 and all(len(tuple(d)) == 2 for d in pair)
    except TypeError:
        valid = False
    if not valid:
        raise ValueError(
            "demonstrations must be ((t1, y1), (t2, y2)), the times and positions the two "
            f"models were learned from, got {type(demonstrations).__name__}"
        )
    out = []
    for i, ((t_i, y_i), model) in enumerate(zip(pair, (first, second), strict=True)):
        try:
            t_i, y_i = as_trajectory(t_i, y_i)
        except ValueError as exc:
            raise ValueError(f"demonstrations[{i}]: {exc}") from None
        if y_i.shape[1] != model.n_dims_:
            raise ValueError(
                f"demonstrations[{i}] has {y_i.shape[1]} dimensions but the model has "
                f"{model.n_dims_}"
            )
        length = float(t_i[-1] - t_i[0])
        if abs(length - model.duration_) > 1e-6 * model.duration_:
            raise ValueError(
                f"demonstrations[{i}] lasts {length:.6g} s but its model was learned over "
                f"{model.duration_:.6g} s: pass the demonstration the model was learned from"
            )
        out.append((t_i, y_i))
    return out[0], out[1]


def insert(
    model: _Model,
    t_start: float,
    t_end: float,
    t_new: ArrayLike,
    y_new: ArrayLike,
    n_kernels: int | None = None,
    phi: float | None = None,
    tolerance: float | None = None,
    relative: bool = True,
) -> _Model:
    """Replace the stretch between two times by a new demonstration of any length (Algorithm 4).

    The new model lasts ``T' = (1 - (x1 - x2)) T + T_M``: the kernels before the stretch are
    scaled into the front of the phase, those after it into the back (both by ``r = T / T'``),
    the kernels centred inside the stretch are dropped, ``N_m`` new kernels are laid evenly in
    the gap between the nearest old kernels that remain (so the spacing has no crowding or
    hole at the junctions), and the new kernels together with the old kernels whose support
    reaches a junction (a constant number) are learned on the edited trajectory: the old
    reproduction before and after, the new segment between.

    The new segment's ends need only be near the old trajectory at ``t_start`` and ``t_end``:
    the offsets are blended away with a quintic smooth step (zero slope and curvature at both
    ends), so the segment keeps its own shape and velocity profile.

    Parameters
    ----------
    model : DMPPlus
        Fitted, linear decay.
    t_start, t_end : float
        Seconds from the start, ``0 <= t_start < t_end <= duration_``; rounded to the nearest
        samples of the model's step ``dt_``.
    t_new : array-like, shape (n_new,)
        Times of the new demonstration; only their spacing counts. A spacing other than
        ``dt_`` is resampled to ``dt_`` (cubic spline, the length rounded to whole steps).
    y_new : array-like, shape (n_new,) or (n_new, n_dims)
    n_kernels : int, optional
        ``N_m``. By default chosen with the MSE threshold ``phi`` by
        :func:`select_n_kernels` on the segment alone or, when no ``phi`` is given either, so
        that the new kernels are as dense in phase as the old ones.
    phi : float, optional
        MSE threshold for choosing ``N_m``, relative to the segment's extent squared unless
        ``relative=False`` (as :func:`select_n_kernels`).
    tolerance : float, optional
        Largest distance allowed between an end of the new segment and the old trajectory,
        in units of ``y``; default 10% of the movement's largest extent.
    relative : bool
        Whether ``phi`` is relative (see :func:`select_n_kernels`).

    Returns
    -------
    DMPPlus
        ``relearned_kernels_`` lists the re-learned kernels, the new ones included;
        ``new_kernels_`` lists the new ones, so the old kernels re-learned are the difference.

    Raises
    ------
    ValueError
        On a model of another formulation, ``t_start >= t_end``, a stretch outside the
        movement, mismatched dimensions, or segment ends farther than ``tolerance``.

    Orientation models (:class:`QuaternionDMPPlus`, :class:`CartesianDMPPlus`) take ``y_new``
    as poses, (n_new, 4) or (n_new, 7); see :mod:`dmpplus.orientation`.
    """
    if isinstance(model, _ChartPrimitive):
        return model._inserted(
            t_start,
            t_end,
            t_new,
            y_new,
            n_kernels=n_kernels,
            phi=phi,
            tolerance=tolerance,
            relative=relative,
        )
    _check_linear(model, "model")
    _check_fresh(model, "model")
    t_new, y_new = as_trajectory(t_new, y_new)
    if y_new.shape[1] != model.n_dims_:
        raise ValueError(f"y_new has {y_new.shape[1]} dimensions but the model has {model.n_dims_}")
    t_start, t_end = float(t_start), float(t_end)
    if not t_start < t_end:
        raise ValueError(f"t_start must be before t_end, got t_start={t_start}, t_end={t_end}")
    length = model.duration_
    if t_start < -1e-9 * length or t_end > length * (1 + 1e-9):
        raise ValueError(
            f"the stretch [{t_start}, {t_end}] s lies outside the movement [0, {length}] s"
        )
    dt = model.dt_
    k_a, k_b = round(t_start / dt), round(t_end / dt)
    if k_a >= k_b:
        raise ValueError(
            f"the stretch [{t_start}, {t_end}] s is shorter than one sample step ({dt} s)"
        )
    segment = _resample(t_new, y_new, dt)
    old = model.rollout()
    segment = _blend_ends(segment, old[k_a], old[k_b], _tolerance(old, tolerance))
    y = np.vstack([old[:k_a], segment, old[k_b + 1 :]])
    new_length = (y.shape[0] - 1) * dt
    r = length / new_length
    x_b = 1.0 - k_b * dt / length  # old phase of the stretch's end
    left, right = _scaled_left(model, r), _scaled_right(model, r)  # r > 1 for a shorter segment
    junction_a, junction_b = 1.0 - k_a * dt / new_length, r * x_b
    # Old kernels centred in the replaced stretch go; the new ones fill the gap between the
    # nearest old kernels that stay, evenly, so the spacing has no crowding at the junctions.
    front = left.centers_ >= junction_a
    back = right.centers_ <= junction_b
    gap_hi = left.centers_[front].min() if front.any() else junction_a
    gap_lo = right.centers_[back].max() if back.any() else junction_b
    old_spacing = float(np.median(left.radii_)) * model.p / model.q
    n_m = _segment_kernels(
        model, segment, dt, n_kernels, phi, gap=(gap_hi - gap_lo) / old_spacing, relative=relative
    )
    fresh = _even_kernels(gap_lo, gap_hi, n_m + 2, model.p, model.q, model.n_dims_)
    fresh = {name: value[1:-1] for name, value in fresh.items()}
    parts = {
        name: np.concatenate([getattr(right, name)[back], fresh[name], getattr(left, name)[front]])
        for name in _KERNEL_ARRAYS
    }
    first_new = int(back.sum())
    return _relearn(
        model,
        parts,
        t=dt * np.arange(y.shape[0]),
        y=y,
        goal=model.goal_,
        junctions=(junction_b, junction_a),
        always=np.arange(first_new, first_new + n_m),
        extra={"y0_": y[0].copy(), "yd0_": (y[1] - y[0]) / dt if k_a == 0 else model.yd0_},
    )


def insert_phase(
    model: DMPPlus, x1: float, x2: float, t_new: ArrayLike, y_new: ArrayLike, **kwargs: Any
) -> DMPPlus:
    """:func:`insert` with the stretch given by its phases ``1 >= x1 > x2 >= 0``."""
    _check_linear(model, "model")
    if not x1 > x2:
        raise ValueError(f"x1 must be greater than x2 (the phase decreases), got {x1}, {x2}")
    if not (0.0 <= x2 and x1 <= 1.0):
        raise ValueError(f"phases must lie in [0, 1], got x1={x1}, x2={x2}")
    t = model.duration_
    return insert(model, (1.0 - x1) * t, (1.0 - x2) * t, t_new, y_new, **kwargs)


# -- helpers ------------------------------------------------------------------------------


def _relearn(
    template: DMPPlus,
    parts: dict[str, np.ndarray],
    t: np.ndarray,
    y: np.ndarray | _Demonstration,
    goal: np.ndarray,
    junctions: tuple[float, ...],
    extra: dict[str, np.ndarray],
    always: np.ndarray | None = None,
    smoothing: float = SMOOTHING,
) -> DMPPlus:
    """Assemble a model of ``t.shape[0]`` samples at times ``t`` (n,) that should follow ``y``,
    and re-learn the kernels around ``junctions`` (and ``always``) by least squares on
    position, eq. (10), with the jerk weighted by ``smoothing``.

    ``y`` is either positions (n, n_dims) at ``t`` that outside the re-learned kernels'
    support are the rollout of the other kernels
    (:func:`~dmpplus.relearning.fit_through_integrator`), or a :class:`_Demonstration`
    (:func:`~dmpplus.relearning.fit_to_demonstration`).

    The re-learned kernels are those whose support, widened by :data:`JUNCTION_MARGIN`
    spacings, reaches a junction: a number that does not depend on the model's size.
    """
    length = float(t[-1] - t[0])
    c, theta = parts["centers_"], parts["radii_"]
    spacing = theta * template.p / template.q
    reaches = np.zeros(c.shape[0], dtype=bool)
    for x_j in junctions:
        reaches |= np.abs(c - x_j) <= theta + JUNCTION_MARGIN * spacing
    if always is not None:
        reaches[always] = True
    which = np.flatnonzero(reaches)
    order = np.argsort(c, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.shape[0])
    parts["weights_"][which], parts["biases_"][which] = 0.0, 0.0
    fitted = {name: value[order] for name, value in parts.items()}
    result = _with(
        template,
        **fitted,
        **extra,
        goal_=np.asarray(goal, dtype=float).copy(),
        dt_=length / (t.shape[0] - 1),
        phase_period_=length,
        phase_start_=1.0,
        n_samples_=int(t.shape[0]),
    )
    free = np.sort(rank[which])
    if isinstance(y, _Demonstration):
        w, b = fit_to_demonstration(result, free, *y, smoothing=smoothing)
    else:
        w, b = fit_through_integrator(result, free, t - t[0], y, smoothing=smoothing)
    result.weights_[free], result.biases_[free] = w, b
    result.relearned_kernels_ = free
    if always is not None:
        result.new_kernels_ = np.sort(rank[always])
    return result


def _with(model: DMPPlus, **attributes: Any) -> DMPPlus:
    """A copy of a fitted model with some fitted attributes replaced."""
    params = model.get_params()
    new = DMPPlus(**params)
    for name in (
        "y0_",
        "goal_",
        "yd0_",
        "dt_",
        "n_samples_",
        "n_dims_",
        "phase_period_",
        "phase_start_",
        *_KERNEL_ARRAYS,
    ):
        value = getattr(model, name)
        setattr(new, name, value.copy() if isinstance(value, np.ndarray) else value)
    for name, value in attributes.items():
        setattr(new, name, value)
    return new  # constructor arguments as given: the kernels in use are n_kernels_


def _even_kernels(
    lo: float, hi: float, n: int, p: float, q: float, n_dims: int
) -> dict[str, np.ndarray]:
    """``n`` kernels spread over the phase interval [lo, hi] as eq. (8) spreads them over [0, 1]."""
    spacing = (hi - lo) / (n - 1)
    return {
        "centers_": np.linspace(lo, hi, n),
        "widths_": np.full(n, (p / spacing) ** 2),
        "radii_": np.full(n, q * spacing / p),
        "weights_": np.zeros((n, n_dims)),
        "biases_": np.zeros((n, n_dims)),
    }


def _segment_kernels(
    model: DMPPlus,
    segment: np.ndarray,
    dt: float,
    n_kernels: int | None,
    phi: float | None,
    gap: float,
    relative: bool,
) -> int:
    """Number of kernels for a new segment (see :func:`insert`).

    ``gap`` is the length of the phase gap the new kernels fill, in old kernel spacings.
    """
    if n_kernels is not None:
        return check_n_kernels(n_kernels)
    t = dt * np.arange(segment.shape[0])
    if phi is not None:
        params = {k: v for k, v in model.get_params().items() if k not in ("n_kernels", "decay")}
        phi = check_positive(phi, "phi")
        return select_n_kernels(t, segment, phi=phi, relative=relative, **params).n_kernels
    return max(2, round(gap) - 1)


def _resample(t: np.ndarray, y: np.ndarray, dt: float) -> np.ndarray:
    """``y`` (n, n_dims) at spacing ``dt``, its length rounded to whole steps."""
    step = (t[-1] - t[0]) / (t.shape[0] - 1)
    if abs(step - dt) <= 1e-6 * dt:
        return y.copy()
    n = max(3, round((t[-1] - t[0]) / dt) + 1)
    s = (t - t[0]) / (t[-1] - t[0])
    resampled: np.ndarray = CubicSpline(s, y, axis=0)(np.linspace(0.0, 1.0, n))
    return resampled


def _tolerance(old: np.ndarray, tolerance: float | None) -> float:
    if tolerance is not None:
        return check_positive(tolerance, "tolerance")
    return END_TOLERANCE * max(float(np.ptp(old, axis=0).max()), np.finfo(float).tiny)


def _blend_ends(segment: np.ndarray, start: np.ndarray, end: np.ndarray, tol: float) -> np.ndarray:
    """Shift a segment's ends onto ``start`` and ``end`` with a quintic smooth step."""
    for name, have, want in (("start", segment[0], start), ("end", segment[-1], end)):
        gap = float(np.linalg.norm(have - want))
        if gap > tol:
            raise ValueError(
                f"the new segment's {name} is {gap:.4g} away from the learned trajectory "
                f"there (tolerance {tol:.4g}): demonstrate from closer to that point, or pass a "
                "larger tolerance"
            )
    s = np.linspace(0.0, 1.0, segment.shape[0])[:, None]
    step = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    blended: np.ndarray = segment + (1.0 - step) * (start - segment[0]) + step * (end - segment[-1])
    return blended


def _check_linear(model: object, name: str) -> None:
    if not isinstance(model, DMPPlus) or model.decay != "linear":
        kind = type(model).__name__
        decay = getattr(model, "decay", None)
        raise ValueError(
            f"{name} must be a DMPPlus with decay='linear' (surgery needs the linear phase), "
            f"got {kind}" + (f" with decay={decay!r}" if decay else "")
        )
    model._check_fitted()


def _check_fresh(model: DMPPlus, name: str) -> None:
    if (
        abs(model.phase_start_ - 1.0) > 1e-12
        or abs(model.phase_period_ - model.duration_) > 1e-9 * model.duration_
    ):
        raise ValueError(
            f"{name} must run its phase from 1 to 0 over its length (a fitted, joined or "
            "inserted model), not a scaled one"
        )


def _check_compatible(first: DMPPlus, second: DMPPlus) -> None:
    _check_fresh(first, "first")
    _check_fresh(second, "second")
    if first.n_dims_ != second.n_dims_:
        raise ValueError(
            f"cannot join a {first.n_dims_}-dimensional model with a "
            f"{second.n_dims_}-dimensional one"
        )
    if first.gains != second.gains:
        raise ValueError(f"cannot join models with different gains: {first.gains}, {second.gains}")


def _check_smoothing(value: Any) -> float:
    try:
        smoothing = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"smoothing must be a number, got {value!r}") from None
    if not (math.isfinite(smoothing) and smoothing >= 0.0):
        raise ValueError(f"smoothing must be a finite number >= 0, got {value!r}")
    return smoothing


def _check_ratio(r: Any) -> float:
    try:
        ratio = float(r)
    except (TypeError, ValueError):
        raise TypeError(f"r must be a number, got {r!r}") from None
    if not 0.0 < ratio < 1.0:
        raise ValueError(f"r must lie in (0, 1), got {ratio}")
    return ratio
