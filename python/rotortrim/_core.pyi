# Type stubs of the compiled module rotortrim._core (crates/rotortrim_py). Private: use the
# public functions of rotortrim, which validate their inputs and document the mathematics.
from typing import Any

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
C128 = NDArray[np.complex128]

class Model:
    name: str
    n_states: int
    n_controls: int
    n_constraints: int
    period: float
    passages_per_period: int
    default_steps_per_period: int
    state_names: list[str]
    control_names: list[str]
    constraint_names: list[str]
    targets: F64
    state_bound: float
    has_exact_jacobian: bool
    constraints: str
    time_unit: str
    rate_unit: str
    state_units: list[str]
    control_units: list[str]
    constraint_units: list[str]
    state_angles: list[bool]
    control_angles: list[bool]
    constraint_angles: list[bool]
    state_groups: list[str]
    state_scales: F64 | None
    control_scales: F64 | None
    output_scale_factor: float | None
    default_disturbance: F64
    default_periods: tuple[int, int]
    def parameter_values(self) -> list[tuple[str, float]]: ...
    def rhs(self, t: float, x: F64, theta: F64) -> F64: ...
    def constraint_integrands(self, t: float, x: F64, theta: F64) -> F64: ...

def builtin_model(name: str, params: list[tuple[str, float]], constraints: str = "") -> Model: ...
def catalogue() -> list[
    tuple[str, str, list[str], list[tuple[str, float | None, float, float, str]]]
]: ...
# `period`: the caller's number of the sampling interval (e.g. period k of a trim), carried into
# the messages of SimulationDiverged and of a user's exception; 0 when not given.
def period_map(model: Model, x0: F64, theta: F64, steps_per_period: int | None = None,
               samples_per_period: int = 1, period: int = 0) -> tuple[F64, F64]: ...
def trajectory(model: Model, x0: F64, theta: F64, steps_per_period: int | None = None,
               samples_per_period: int = 1, period: int = 0) -> tuple[F64, F64, F64, F64]: ...
def jacobian(model: Model, x0: F64, theta: F64, steps_per_period: int | None = None,
             samples_per_period: int = 1, central: bool = True, rel_step: float | None = None,
             serial: bool = False, threads: int | None = None, exact: bool = False,
             period: int = 0) -> tuple[F64, F64, F64, F64]: ...
def discrete_model(j: F64, n_states: int) -> tuple[F64, F64]: ...
def monodromy(j: F64, n_states: int) -> F64: ...
def dare(a: F64, b: F64, q: F64, r: F64) -> tuple[F64, F64, C128, float, int]: ...
def observer_gain(a: F64, c: F64, q: F64, r: F64) -> tuple[F64, F64, C128, float]: ...
def place_poles(a: F64, b: F64, poles: C128) -> F64: ...
def floquet(phi: F64, interval: float) -> tuple[C128, NDArray[np.complex128], C128]: ...
def python_model(
    rhs: Any, constraints: Any | None, vectorized: bool,
    name: str, n_states: int, n_controls: int, n_constraints: int, period: float,
    steps_per_period: int | None = None, targets: list[float] | None = None,
    state_names: list[str] | None = None, control_names: list[str] | None = None,
    constraint_names: list[str] | None = None, state_bound: float | None = None,
    *, time_unit: str | None = None, rate_unit: str | None = None,
    state_units: list[str] | None = None, control_units: list[str] | None = None,
    constraint_units: list[str] | None = None, state_angles: list[bool] | None = None,
    control_angles: list[bool] | None = None, constraint_angles: list[bool] | None = None,
    state_groups: list[str] | None = None, state_scales: F64 | list[float] | None = None,
    control_scales: F64 | list[float] | None = None, output_scale_factor: float | None = None,
    default_disturbance: F64 | list[float] | None = None,
    default_periods: tuple[int, int] | list[int] | None = None,
) -> Model: ...
def cfunc_model(
    rhs_address: int, constraints_address: int | None, owner: Any,
    name: str, n_states: int, n_controls: int, n_constraints: int, period: float,
    steps_per_period: int | None = None, targets: list[float] | None = None,
    state_names: list[str] | None = None, control_names: list[str] | None = None,
    constraint_names: list[str] | None = None, state_bound: float | None = None,
    *, time_unit: str | None = None, rate_unit: str | None = None,
    state_units: list[str] | None = None, control_units: list[str] | None = None,
    constraint_units: list[str] | None = None, state_angles: list[bool] | None = None,
    control_angles: list[bool] | None = None, constraint_angles: list[bool] | None = None,
    state_groups: list[str] | None = None, state_scales: F64 | list[float] | None = None,
    control_scales: F64 | list[float] | None = None, output_scale_factor: float | None = None,
    default_disturbance: F64 | list[float] | None = None,
    default_periods: tuple[int, int] | list[int] | None = None,
) -> Model: ...
# only in a build with the cargo feature test-hooks (maturin develop -F test-hooks)
def _panic_for_test() -> None: ...
