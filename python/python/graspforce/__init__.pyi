"""Type stubs of graspforce: certified minimum contact forces for multifingered grasps."""

import os
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]
WrenchLike = Union[F64, Sequence[float]]

METHODS: tuple[str, ...]
"""Every method's command-line name: socp, ray-shooting, lp-inner, lp-outer, hierarchy."""
MAGNITUDES: tuple[str, ...]
"""normal-sum, normal-max, weighted-sum, weighted-max."""
STATUS_NAMES: tuple[str, ...]
"""Status names by code (Batch.status, Solution.status_code)."""

class Grasp:
    """Contacts on one object: positions, inward normals and friction coefficients."""

    def __init__(
        self,
        positions: ArrayLike,
        normals: ArrayLike,
        mu: ArrayLike,
        mu_spin: Optional[ArrayLike] = None,
        tangents: Optional[ArrayLike] = None,
        name: Optional[str] = None,
    ) -> None: ...
    @staticmethod
    def load(path: PathLike) -> Grasp:
        """Reads a grasp file (OSError if unreadable, ValueError if invalid)."""
    @staticmethod
    def from_json(text: str) -> Grasp:
        """Parses the JSON text of a grasp file."""
    def to_json(self) -> str:
        """The grasp as the JSON text of a grasp file."""
    @property
    def positions(self) -> F64:
        """(m, 3) contact positions."""
    @property
    def normals(self) -> F64:
        """(m, 3) inward unit normals."""
    @property
    def tangents(self) -> F64:
        """(m, 3) first unit tangents."""
    @property
    def mu(self) -> F64:
        """(m,) tangential friction coefficients."""
    @property
    def mu_spin(self) -> F64:
        """(m,) torsional friction coefficients (lengths)."""
    @property
    def name(self) -> Optional[str]: ...
    def __len__(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

class Verification:
    """Residual, cone violation and σ recomputed from a solution's forces."""

    residual: float
    cone_violation: float
    sigma: float
    def passes(self, tolerance: float) -> bool: ...

class Solution:
    """The answer of one solve, in the grasp's units."""

    @property
    def status(self) -> str: ...
    @property
    def status_code(self) -> int: ...
    @property
    def solved(self) -> bool: ...
    @property
    def sigma(self) -> Optional[float]: ...
    @property
    def lower(self) -> Optional[float]: ...
    @property
    def upper(self) -> Optional[float]: ...
    @property
    def gap(self) -> Optional[float]: ...
    @property
    def forces(self) -> Optional[F64]:
        """(m, 3) object-frame contact forces, or None."""
    @property
    def normal_forces(self) -> Optional[F64]:
        """(m,) normal forces."""
    @property
    def spins(self) -> Optional[F64]:
        """(m,) spin moments about the normals."""
    @property
    def tangential(self) -> Optional[F64]:
        """(m, 2) tangential components along each contact's tangents."""
    @property
    def certificate(self) -> Optional[F64]:
        """(6,) infeasibility direction, for status 'infeasible'."""
    @property
    def closest_contact(self) -> Optional[tuple[int, float]]:
        """(contact index, reach) closest to pushing along the certificate, for 'infeasible'."""
    @property
    def accuracy(self) -> Optional[float]:
        """The relative accuracy 'solved' was judged against."""
    @property
    def wrench(self) -> F64: ...
    @property
    def iterations(self) -> int: ...
    @property
    def oracle_calls(self) -> int: ...
    @property
    def facets_visited(self) -> int: ...
    @property
    def located_gap(self) -> Optional[float]: ...
    @property
    def time_s(self) -> float: ...
    def verify(self) -> Verification: ...

class Batch:
    """The answers of Solver.solve_many as arrays (NaN where nothing was reported)."""

    status: npt.NDArray[np.uint8]
    sigma: F64
    lower: F64
    upper: F64
    iterations: npt.NDArray[np.int64]
    time_s: F64
    certificate: F64
    forces: F64
    tangential: F64
    spins: F64
    normal_forces: F64
    def __len__(self) -> int: ...

class Solver:
    """A grasp prepared for one method and magnitude."""

    def solve(self, wrench: WrenchLike, warm: bool = False) -> Solution: ...
    def solve_many(self, wrenches: ArrayLike, threads: Optional[int] = None) -> Batch: ...
    def reset_warm(self) -> None: ...
    @property
    def warm_start(self) -> bool: ...
    @property
    def method(self) -> str: ...
    @property
    def magnitude(self) -> str: ...
    @property
    def settings(self) -> dict[str, Any]: ...
    @property
    def grasp(self) -> Grasp: ...
    @property
    def hierarchy(self) -> Optional[Hierarchy]: ...
    @property
    def contact_count(self) -> int: ...

class Hierarchy:
    """The polytope hierarchy of one grasp under one magnitude."""

    @staticmethod
    def build(
        grasp: Grasp, magnitude: str = "normal-sum", epsilon: Optional[float] = None, **settings: Any
    ) -> Hierarchy: ...
    def save(self, path: PathLike) -> None: ...
    @staticmethod
    def load(path: PathLike, grasp: Grasp, magnitude: str = "normal-sum") -> Hierarchy: ...
    @property
    def report(self) -> dict[str, Any]: ...
    @property
    def facets(self) -> int: ...
    @property
    def memory_bytes(self) -> int: ...
    @property
    def magnitude(self) -> str: ...
    @property
    def grasp(self) -> Grasp: ...
    @property
    def settings(self) -> dict[str, Any]: ...

def prepare(
    grasp: Grasp,
    magnitude: Optional[str] = None,
    method: Optional[str] = None,
    tolerance: Optional[float] = None,
    hierarchy: Optional[Hierarchy] = None,
    **settings: Any,
) -> Solver:
    """A Solver for `method` (default 'hierarchy') minimizing `magnitude` (default 'normal-sum')."""

def default_settings(method: str) -> dict[str, Any]:
    """Every setting of `method` with its default."""
