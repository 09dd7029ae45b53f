"""Shape descriptors of one feature mesh: key points, PFH (local) and thickness histogram (global).

NumPy, SciPy and scikit-learn only: they take arrays, so they run on any triangle mesh.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ffc_cad.descriptors.casting import casting_descriptor, ray_reach_mm
from ffc_cad.descriptors.fpfh import fpfh_descriptors
from ffc_cad.descriptors.keypoints import keypoint_options, n_keypoints_for, sample_keypoints
from ffc_cad.descriptors.pfh import pfh_descriptors
from ffc_cad.descriptors.proportions import proportion_descriptor
from ffc_cad.descriptors.thickness import thickness_histogram
from ffc_cad.mesh.surface import SurfaceMesh
from ffc_cad.params import Params

__all__ = ["FeatureDescriptor", "describe", "n_keypoints_for", "sample_keypoints", "pfh_descriptors",
           "fpfh_descriptors", "thickness_histogram", "proportion_descriptor", "casting_descriptor"]


@dataclass
class FeatureDescriptor:
    """The descriptors of one feature.

    Attributes:
        keypoints: (k,) int64 vertex indices of the key points.
        keypoint_xyz: (k, 3) float64 their positions.
        pfh: (k, N_pfh) float64 PFH rows (each sums to 1); FPFH rows when
            ``params.local_descriptor == "fpfh"``.
        th: (N_th,) float64 thickness histogram (sums to 1, or zeros).
        timings: seconds per stage: "keypoints", "pfh", "th".
        keypoint_normals: (k, 3) float64 outward normals at the key points.
        shape: (n_orient + 3,) float64 orientation histogram and proportions
            (:mod:`ffc_cad.descriptors.proportions`); None when not computed.
        casting: (N_CASTING,) float64 casting-engineer block (:mod:`ffc_cad.descriptors.casting`);
            None when not computed.
    """

    keypoints: np.ndarray
    keypoint_xyz: np.ndarray
    pfh: np.ndarray
    th: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)
    keypoint_normals: np.ndarray | None = None
    shape: np.ndarray | None = None
    casting: np.ndarray | None = None


def describe(mesh: SurfaceMesh, params: Params) -> FeatureDescriptor:
    """Key points, PFHs and thickness histogram of a feature mesh.

    Args:
        mesh: the dense feature mesh (outward normals).
        params: the method parameters.

    Returns:
        The feature's :class:`FeatureDescriptor`.

    Raises:
        ValueError: the mesh has fewer than ``params.min_vertices`` vertices, or an unknown
            ``params.local_descriptor``.
    """
    n = mesh.n_vertices
    if n < params.min_vertices:
        raise ValueError(
            f"feature mesh too small for key points: {n} vertices, fewer than min_vertices = {params.min_vertices}"
            f" (about {params.min_vertices * 0.22 * params.target_edge_mm ** 2 / 0.25:.0f} mm2 of surface)")
    # small features keep at least min_keypoints key points: N_v / 100 alone would give a 5 mm boss
    # only a handful, too few for a word histogram or a thickness histogram
    # and large ones at most max_keypoints: the histograms are normalised, more points only add cost
    k = min(n, max(min(n_keypoints_for(n, params), params.max_keypoints), params.min_keypoints))
    t0 = time.perf_counter()
    kp = sample_keypoints(mesh.vertices, k, **keypoint_options(params))
    t1 = time.perf_counter()
    local = {"pfh": pfh_descriptors, "fpfh": fpfh_descriptors}.get(params.local_descriptor)
    if local is None:
        raise ValueError(f"unknown local_descriptor {params.local_descriptor!r} (use 'pfh' or 'fpfh')")
    pfh = local(mesh.vertices, mesh.normals, mesh.triangles, kp, radius=params.pfh_radius_mm,
                bins=params.pfh_bins, euclidean_fallback=params.pfh_euclidean_fallback)
    t2 = time.perf_counter()
    th = thickness_histogram(mesh.vertices[kp], mesh.normals[kp], bins=params.th_bins,
                             max_mm=params.th_max_mm, sign=params.th_sign)
    t3 = time.perf_counter()
    kp_xyz = np.asarray(mesh.vertices, np.float64)[kp]
    kp_n = np.asarray(mesh.normals, np.float64)[kp]
    shape = proportion_descriptor(kp_xyz, kp_n, n_orient=params.orient_bins, up_switch=params.up_switch)
    t4 = time.perf_counter()
    casting = casting_descriptor(mesh.vertices, mesh.triangles, mesh.normals, kp,
                                 max_mm=ray_reach_mm(mesh.vertices, params.th_max_mm, params.casting_reach),
                                 wall_deg=params.casting_wall_deg, up_switch=params.up_switch)
    t5 = time.perf_counter()
    return FeatureDescriptor(keypoints=kp, keypoint_xyz=kp_xyz, pfh=pfh, th=th,
                             timings={"keypoints": t1 - t0, "pfh": t2 - t1, "th": t3 - t2, "shape": t4 - t3,
                                      "casting": t5 - t4},
                             keypoint_normals=kp_n, shape=shape, casting=casting)
