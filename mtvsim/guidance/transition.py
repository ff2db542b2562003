"""A reference that passes from the previous spline to a re-made one without a jump.

Frame: map frame ``(east, north)`` [m]; headings are compass angles [rad], clockwise from north.

When the vehicle passes a waypoint the five-point spline is re-made with that waypoint as its
first control point (paper §III.B). The new curve is not the old one: a clamped spline of
degree ``T`` cuts each corner by a different amount depending on which points surround it, so
at the vehicle's position the two curves lie up to 2–3 m apart (degree 4 on a one-cell step).
Handing the MPC the new curve at once is a step in its reference, which it then tracks like
any step — the error the higher degrees are meant to avoid.

:class:`BlendedReference` is the curve the vehicle follows meanwhile: up to the vehicle's
position at the re-make it is the old curve; over the next ``blend_m`` metres it moves onto the
new one with a quintic smoothstep weight (C2, so curvature stays continuous for ``T ≥ 3``);
beyond that it is the new curve. It is parametrised by the new curve's arc length; points on
the old curve are taken at the same distance from the vehicle's projection, so the parameter
stays arc length to second order in the (small) angle between the curves.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from mtvsim.guidance.bspline import ArcLengthPath, ReferenceTrajectory
from mtvsim.guidance.kernels import blend_weights, chain_points, polyline_nearest

__all__ = ["BlendedReference", "smootherstep"]

_TABLE_STEP_M = 0.5
"""Spacing [m] of the projection table over the blend (chord error < 1 mm at 65 m radius)."""

_TABLE_PAD_M = 25.0
"""How far [m] the projection table reaches before and after the blend."""

_DIFF_M = 0.05
"""Half-step [m] of the central difference for the tangent inside the blend."""


def smootherstep(x: np.ndarray) -> np.ndarray:
    """Quintic smoothstep ``6x⁵ − 15x⁴ + 10x³`` on ``x`` clipped to ``[0, 1]``.

    Zero first and second derivatives at both ends.
    """
    x = np.minimum(np.maximum(np.asarray(x, dtype=float), 0.0), 1.0)  # np.clip, faster
    return x * x * x * (10.0 + x * (6.0 * x - 15.0))


class BlendedReference(ArcLengthPath):
    """The old reference up to the vehicle, then a smooth passage onto the new spline.

    Make one with :meth:`handover`, at the vehicle's position when the spline is re-made.

    Parameters
    ----------
    old : ReferenceTrajectory or BlendedReference
        The reference the vehicle was following.
    new : ReferenceTrajectory
        The re-made spline.
    s_start_m : float
        Arc length [m] on ``new`` where the passage starts (the vehicle's projection).
    old_offset_m : float
        Arc length on ``old`` minus arc length on ``new`` for the same point of the blend [m].
    blend_m : float
        Length [m] of the passage along the new curve.

    Notes
    -----
    ``degree`` and ``points_en`` are the new spline's (the one being taken over); arc length
    ``s`` is the new curve's, so ``[0, length_m]`` covers the same stretch of plan as the new
    spline, with the old curve standing in for it behind the vehicle.
    """

    def __init__(
        self,
        old: ReferenceTrajectory | BlendedReference,
        new: ReferenceTrajectory,
        s_start_m: float,
        old_offset_m: float,
        blend_m: float,
    ) -> None:
        if not blend_m > 0.0:
            raise ValueError(f"blend_m: {blend_m}; must be > 0")
        self.old = old
        self.new = new
        self.s_start_m = float(s_start_m)
        self.old_offset_m = float(old_offset_m)
        self.blend_m = float(blend_m)
        self.degree = new.degree
        self.points_en = new.points_en
        self.length_m = new.length_m

    # The packed chain and the projection table are made when first asked for: a passage
    # that :meth:`ahead_of` makes to stand inside a newer one as its old curve is only read
    # through the newer one's chain, so it never needs either.
    @cached_property
    def _chain(self) -> tuple[np.ndarray, ...]:
        return _pack_chain(self)

    @cached_property
    def _s_tab(self) -> np.ndarray:
        lo = self.s_start_m - _TABLE_PAD_M
        hi = self.s_start_m + self.blend_m + _TABLE_PAD_M
        return np.linspace(lo, hi, int(np.ceil((hi - lo) / _TABLE_STEP_M)) + 1)

    @cached_property
    def _xy_tab(self) -> np.ndarray:
        return self.point_at(self._s_tab)

    @cached_property
    def _ab_tab(self) -> np.ndarray:
        return self._xy_tab[1:] - self._xy_tab[:-1]  # the polyline's segments

    @cached_property
    def _ab2_tab(self) -> np.ndarray:
        return np.sum(self._ab_tab * self._ab_tab, axis=1)

    @classmethod
    def handover(
        cls,
        old: ReferenceTrajectory | BlendedReference,
        new: ReferenceTrajectory,
        position_en: np.ndarray,
        blend_m: float,
    ) -> BlendedReference:
        """Passage from ``old`` to ``new`` starting at the vehicle's position ``(east, north)`` [m].

        The vehicle's projections on the two curves are matched, so at the vehicle the blend is
        where the old reference was.
        """
        pos = np.asarray(position_en, dtype=float).reshape(2)
        s_start = new.project(pos[0], pos[1])
        s_old = old.project(pos[0], pos[1])
        return cls(_ahead(old, s_old), new, s_start, s_old - s_start, blend_m)

    def ahead_of(self, s_m: float) -> ReferenceTrajectory | BlendedReference:
        """The simplest reference equal to this one at arc lengths ``>= s_m`` [m].

        A passage that is over by ``s_m`` is just its new spline; older passages inside the old
        curve are dropped the same way. Re-makes that come faster than the passages then keep
        the chain as short as the overlap of the passages, not as long as the mission.
        """
        if s_m >= self.s_end_m:
            return self.new
        old = _ahead(self.old, s_m + self.old_offset_m)
        if old is self.old:
            return self
        return BlendedReference(old, self.new, self.s_start_m, self.old_offset_m, self.blend_m)

    @property
    def s_end_m(self) -> float:
        """Arc length [m] where the passage ends and the curve is the new spline."""
        return self.s_start_m + self.blend_m

    def weight(self, s_m: np.ndarray) -> np.ndarray:
        """Share of the new curve at arc length ``s_m`` [m]: 0 behind the start, 1 past the end."""
        return smootherstep((np.asarray(s_m, dtype=float) - self.s_start_m) / self.blend_m)

    def point_at(self, s_m: float | np.ndarray) -> np.ndarray:
        """Position ``(east, north)`` [m] at arc length ``s_m`` [m]; ndarray[..., 2].

        Every level of the chain of passages in one compiled call
        (:func:`~mtvsim.guidance.kernels.chain_points`): the numbers of
        :meth:`point_at_numpy`, bit for bit.
        """
        shape = np.shape(s_m)
        s = np.asarray(s_m, dtype=float).ravel()
        return chain_points(s, *self._chain).reshape((*shape, 2))

    def point_at_numpy(self, s_m: float | np.ndarray) -> np.ndarray:
        """:meth:`point_at` by numpy calls (the reference of the compiled one); the curves
        inside are evaluated by their own ``point_at_numpy``."""
        s = np.atleast_1d(np.asarray(s_m, dtype=float))
        w = self.weight(s)
        out = np.asarray(self.new.point_at_numpy(s), dtype=float).reshape(s.size, 2)
        part = w < 1.0
        if part.any():
            p_old = self.old.point_at_numpy(s[part] + self.old_offset_m)
            p_old = np.asarray(p_old).reshape(-1, 2)
            out[part] = (1.0 - w[part])[:, None] * p_old + w[part][:, None] * out[part]
        return out.reshape((*np.shape(s_m), 2))

    def heading_at(self, s_m: float | np.ndarray) -> np.ndarray:
        """Compass heading [rad] of the tangent at arc length ``s_m`` [m]."""
        s = np.atleast_1d(np.asarray(s_m, dtype=float)).ravel()
        inside = blend_weights(s, self.s_start_m, self.blend_m) < 1.0  # self.weight(s) < 1
        h = np.empty(s.size)
        if not inside.all():  # the new spline's own tangent where the passage is over
            h[~inside] = np.asarray(self.new.heading_at(s[~inside]), dtype=float).reshape(-1)
        if inside.any():
            # Both ends of every difference in one evaluation (each point is computed element
            # by element, so this is the same as two calls; it halves the recursion's calls).
            si = s[inside]
            ends = self.point_at(np.concatenate([si + _DIFF_M, si - _DIFF_M]))
            d = ends[: si.size] - ends[si.size :]
            h[inside] = np.arctan2(d[:, 0], d[:, 1])
        return h.reshape(np.shape(s_m))

    def project(self, east_m: float, north_m: float) -> float:
        """Arc length [m] of the nearest point of the curve to a point.

        On the passage (and ``_TABLE_PAD_M`` either side) the nearest point of a 0.5 m
        polyline; past it the new spline's own projection, behind it the old curve's.
        """
        i, t = polyline_nearest(
            self._xy_tab, self._ab_tab, self._ab2_tab, float(east_m), float(north_m)
        )
        return self._projected(east_m, north_m, i, t)

    def _projected(self, east_m: float, north_m: float, i: int, t: float) -> float:
        """Arc length of the point at fraction ``t`` of the table's segment ``i`` [m], or the
        neighbour curve's projection when that point is the table's first or last."""
        if i == self._ab_tab.shape[0] - 1 and t == 1.0:
            return max(self.new.project(east_m, north_m), float(self._s_tab[-1]))
        if i == 0 and t == 0.0:
            return min(self.old.project(east_m, north_m) - self.old_offset_m, self._s_tab[0])
        return float(self._s_tab[i] + t * (self._s_tab[i + 1] - self._s_tab[i]))

    def project_numpy(self, east_m: float, north_m: float) -> float:
        """:meth:`project` by numpy calls (the reference of the compiled one)."""
        p = np.array([east_m, north_m], dtype=float)
        a, b = self._xy_tab[:-1], self._xy_tab[1:]
        ab = b - a
        t = np.clip(np.sum((p - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
        d2 = np.sum((a + t[:, None] * ab - p) ** 2, axis=1)
        i = int(np.argmin(d2))
        return self._projected(east_m, north_m, i, float(t[i]))


def _pack_chain(ref: BlendedReference) -> tuple[np.ndarray, ...]:
    """The arrays :func:`~mtvsim.guidance.kernels.chain_points` reads for ``ref``: its levels
    ``(s_start, blend, old_offset)`` outermost first, the splines' ``meta`` and ``imeta``
    rows, and the tables of each level's new spline and of the innermost old one,
    concatenated.

    Each spline's sizes and end data are read once (``ReferenceTrajectory.chain_pack``) and
    the offsets summed in Python: a re-make packs a chain of one or two levels, where numpy's
    per-call cost was most of the packing (its numpy reference, as first written:
    ``tests/test_guidance_remake.py``)."""
    levels, splines = _walk(ref)
    packs = [r.chain_pack for r in splines]
    offsets = [0] * 6
    imeta = []
    for sizes, kk, _meta in packs:
        imeta.append([*offsets, *kk])
        offsets = [a + b for a, b in zip(offsets, sizes, strict=True)]
    imeta.append([*offsets, 0, 0])
    meta = np.array([m for _, _, m in packs], dtype=float)
    return (levels, meta, np.array(imeta, dtype=np.int64), *_side_by_side(splines))


def _walk(ref: BlendedReference) -> tuple[np.ndarray, list[ReferenceTrajectory]]:
    """``ref``'s levels ``[n, 3]`` (s_start, blend, old_offset) [m], outermost first, and
    its splines: each level's new one, then the innermost old one."""
    levels, splines = [], []
    node = ref
    while isinstance(node, BlendedReference):
        levels.append((node.s_start_m, node.blend_m, node.old_offset_m))
        splines.append(node.new)
        node = node.old
    splines.append(node)
    return np.array(levels, dtype=float).reshape(-1, 3), splines


def _side_by_side(splines: list[ReferenceTrajectory]) -> tuple[np.ndarray, ...]:
    """The splines' tables concatenated, field by field (s and u tables, knots, coefficients,
    derivative knots and coefficients, Hermite columns), as ``chain_points`` reads them."""
    tb = [r._tables for r in splines]
    return (
        np.concatenate([x.s_tab for x in tb]),
        np.concatenate([x.u_tab for x in tb]),
        np.concatenate([x.t for x in tb]),
        np.concatenate([x.c for x in tb]),
        np.concatenate([x.dt for x in tb]),
        np.concatenate([x.dc for x in tb]),
        np.ascontiguousarray(np.concatenate([x.hc for x in tb], axis=1)),
    )


def _ahead(ref, s_m: float):
    """``ref`` simplified for arc lengths ``>= s_m`` (a spline is already as simple as it gets)."""
    return ref.ahead_of(s_m) if isinstance(ref, BlendedReference) else ref
