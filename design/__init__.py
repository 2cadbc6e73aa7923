"""ncskit.design: plants, the RBF basis, observer/predictor/controller design and the symbolic loop."""
from . import benchmarks  # noqa: F401  (registers the shipped plants)
from .basis import RBFBasis
from .benchmarks import BENCHMARK_DESIGNS, pendulum_design, third_order_design, van_der_pol_design
from .closed_loop import (
    LoopRollout,
    controller_layout,
    controller_step,
    initial_controller_state,
    initial_loop_state,
    loop_layout,
    loop_rollout,
    loop_step,
    plant_step,
)
from .design import DESIGN_FORMAT, Design, load_design, save_design
from .layout import Layout, aux_layout, diag_layout, weight_layout
from .model import NNModel, TrueModel, regressor, rk4
from .observer import ObserverGains, design_observer
from .plant import Box, Plant
from .plant_registry import build_plant, register_plant, registered_plants
from .predictors import (
    PredictorKind,
    PredictorStep,
    predictor_kind,
    predictor_kinds,
    register_predictor,
    registered_predictors,
    unregister_predictor,
)
from .settings import (
    AdaptationSettings,
    BasisSettings,
    CompanionSettings,
    ControllerSettings,
    ObserverSettings,
    PlantSettings,
    PredictorSettings,
    ReferenceSettings,
    ScenarioSettings,
    TimingSettings,
)

__all__ = [name for name in dir() if not name.startswith("_")]
