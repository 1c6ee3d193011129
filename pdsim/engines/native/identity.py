"""Code digests of the native engine that compute the same numbers as an earlier one.

The native engine's version (and so every native run's key) holds the digest
of its code (:data:`pdsim.engines.native.engine.CODE`), because a change there may
change what it computes. A change that provably does not, such as the hook
for particle frames, would otherwise turn every finished native run into a
pending one. An entry here says: this digest computes, bit for bit, what that
earlier digest computed, so its runs keep their keys. The claim is checked by
``tests/engines/test_native_identity.py``, which holds hashes of the series the
earlier code computed; an entry without that check passing is a lie.
"""

from __future__ import annotations

EQUIVALENT = {
    # particle frames (pdsim run --dump-every): calls into the kernel may also end on frame steps,
    # which are sample steps; the series are identical (test_native_identity)
    "76e0f5e97b576df5": "2e44640612d10c8e",
    # the package in layers: the engine's modules import from their new places, the engine class
    # declares its capabilities (stops_early, stop_all, warm_up) and the kernels' compile step can say
    # it is compiling; the kernels themselves are unchanged but for docstrings (test_native_identity)
    "906a746f9dd71df7": "76e0f5e97b576df5",
    # warm_up(load=False): a campaign's runner no longer loads kernels its workers will load; the
    # kernels and what a run computes are unchanged (test_native_identity)
    "aeba2694b0106ead": "906a746f9dd71df7",
    # the blocked path for big beds on several threads, which computes the serial path's numbers bit for
    # bit (test_native_blocked); the serial path's step in helpers both paths share, and numpy's error
    # model (a division by zero gives inf, which the engine's finiteness check reports, where it raised),
    # with the same numbers (test_native_identity)
    "810e1009d36ca4bf": "aeba2694b0106ead",
    # the lid of a closed box (a sixth face, and the strict 1D column's second wall) and the cylinder; an open box's
    # faces are tested and summed as before, with the same numbers (test_native_identity, test_native_blocked)
    "c354154e6313c5ea": "810e1009d36ca4bf",
    # the planar wall and the cylinder's wall share their contact helper (_surface); the same operations,
    # so the same numbers, open and closed (test_native_identity, test_native_blocked)
    "d31731bbe7f90043": "c354154e6313c5ea",
    # triangle-mesh contact (a mesh cavity, or the box's own triangles): a branch the box and the cylinder
    # never take, and their analytic faces in a helper of their own; the same operations, so the same
    # numbers (test_native_identity, test_native_blocked)
    "3ca09b74f0154aea": "d31731bbe7f90043",
    # spheres of several classes (each sphere's radius, mass and kick factors; the pair law of its pair of
    # classes): the paper's grains are one class of the same values, their sums in the same order, so the
    # same numbers (test_native_identity, test_native_blocked)
    "f93db64295a82345": "3ca09b74f0154aea",
    # a mesh's edges and corners take contacts by LIGGGHTS's rules (which triangle holds a shared edge or
    # corner; none at a corner between edges in line): what meets no mesh is unchanged, and a mesh's
    # runs have its edges' and corners' flags in their digest (test_native_identity)
    "cef186e6113262e2": "f93db64295a82345",
    # one class of spheres compiles to the arithmetic of one radius and one pair law (helpers specialised
    # on which kind of classes the kernels get), several to the lookups: the same numbers either way
    # (test_native_identity, test_native_blocked, the grains' crossval keys)
    "e2c871e745018a38": "cef186e6113262e2",
    # run health: a fixed settling runs its last window apart and the drive stops a call at the end
    # of the transient, both step for step one call (calls ending on samples; the clock is not read while
    # settling); the bed's state is read from copies; the kernels also sum the contacts' dissipation (each
    # sphere's dissipative force, in a workspace of its own, times its full-step velocity) and the
    # box's work, beside forces computed as before: the series are the same (test_native_identity,
    # test_native_blocked)
    "e13d9f567db08bb8": "e2c871e745018a38",
    # each sphere keeps its reach of a mesh (the triangles near it, rebuilt once it has moved a margin) instead
    # of scanning its grid cell every step: the same contacts, summed in the mesh's order, so the same
    # numbers (test_native_identity's mesh cavities, test_mesh_reach)
    "f6efb26188e13215": "e13d9f567db08bb8",
    # spheres of several sizes: a pair is listed within its own two radii and the skin (pairs listed farther
    # never touched before the next build), the half kicks over flat arrays of each component's factor, and a
    # sphere's law on a wall looked up only near one: the same contacts and operations in the same order
    # (test_native_identity's beds of several sizes, test_native_blocked)
    "1e547bc3530416ff": "f6efb26188e13215",
    # the half kicks' per-sphere factors as they were (N) beside each component's (N x 3) for spheres of several
    # classes (the one class's loops read N x 3 factors ten per cent slower), and a sphere's law on a wall
    # looked up where it was: the same numbers (test_native_identity, test_native_blocked)
    "e18dd2cb96a07602": "1e547bc3530416ff",
    # the half kicks as they were for every bed: any loop of spheres of several classes beside one class's made
    # one class's steps slower (5-10 %, side by side); pairs stay listed within their own radii and the skin
    "248a4abec807fb73": "e18dd2cb96a07602",
    # the first run's note of how long the kernels take to compile, as measured: a message, not a computation
    "eabda220c418e69e": "248a4abec807fb73",
    # the serial kernels load from numba's cache without numba's registries first (the same machine code):
    # the kernels are unchanged (test_native_identity)
    "0125e11bfbac1852": "248a4abec807fb73",
    # both of the two above, and the load falling back to numba's own where numba's cache is built otherwise
    "a143f39a18274e98": "248a4abec807fb73",
    # the code above with a mesh's triangles copied into a writable array (a mesh cavity's are shared read-only,
    # and numba compiled every kernel again for the read-only type): the same values, so the same numbers
    # (test_native_identity)
    "9446cdaedfd7f183": "a143f39a18274e98",
    # a drive axis, a force on the primary and a structure's modes: runs along z, driven through the base, on
    # the primary compute what they did bit for bit (the series of a q1d, 3d, 1d and kinematic run compared
    # byte for byte against the code before, 2026-12-24; test_native_identity)
    "503e66e51e3fa026": "9446cdaedfd7f183",
    # the modes integrated in the coordinates of the absolute motion, p = q + Gamma u_b (the primary's Eq. 2 in
    # form): runs on the primary compute what they did (the same four series compared byte for byte, 2026-12-24)
    "642e21467d20844e": "9446cdaedfd7f183",
    # a sphere's velocity against the box read only where it meets a face, and whether the modes are coupled
    # decided once a call: the same numbers (the four series of the primary and a sideways run on two modes and
    # a force-driven one along y compared byte for byte against the code before, 2026-12-24)
    "f990bfeb06ad93f4": "642e21467d20844e",
}
"""digest -> the earlier digest whose numbers it reproduces (the key a run keeps)."""


def canonical(digest: str) -> str:
    """The earliest digest known to compute what ``digest`` computes."""
    while digest in EQUIVALENT:
        digest = EQUIVALENT[digest]
    return digest
