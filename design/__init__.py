"""ncskit.design: plants, the RBF basis, observer/predictor/controller design and the symbolic loop.

The public API, by concept:

- the design: ``Design``, ``load_design``, ``save_design``, the settings of each section, the file
  format (``DESIGN_FORMAT``, ``DesignFormatWarning``) and the shipped ``*_design()`` benchmarks;
- plants: ``Plant``, ``Box``, ``register_plant``, ``build_plant``, ``registered_plants``; a user's plant from a
  design file: ``plant_from_settings``, ``load_builder``, ``parse_expression`` (``Expression``);
- the parts derived from a design: ``RBFBasis``, ``ObserverGains``, ``design_observer``, the extended observer
  ``ExtendedObserverGains``, ``design_extended_observer``, the reference shaping ``ReferenceShaping``,
  ``reference_shaping``, the models ``NNModel``, ``TrueModel``, ``regressor`` and the integrator ``rk4``;
- predictors: ``PredictorKind``, ``PredictorStep`` and the registry functions;
- the loop as CasADi Functions: ``controller_step``, ``plant_step``, ``loop_step``, ``loop_rollout``
  (``LoopRollout``) and their states ``initial_controller_state``, ``initial_loop_state``; the delay bounds of
  the time-stamped loop of a ``[network]`` table (``NetworkSettings``), ``network_bounds``;
- state layouts: ``Layout``, ``controller_layout``, ``loop_layout``, ``weight_layout``, ``aux_layout``,
  ``diag_layout``;
- signals: ``Disturbance``.
"""
from .basis import RBFBasis
from .benchmarks import (
    BENCHMARK_DESIGNS,
    pendulum_design,
    pendulum_eso_design,
    pendulum_fast_design,
    third_order_design,
    van_der_pol_design,
)
from .closed_loop import (
    LoopRollout,
    controller_layout,
    controller_step,
    estimate_copies,
    initial_controller_state,
    initial_loop_state,
    loop_layout,
    loop_rollout,
    loop_step,
    network_bounds,
    plant_step,
)
from .design import Design, load_design, save_design
from .extended_observer import ExtendedObserverGains, design_extended_observer
from .file_format import DESIGN_FORMAT, DesignFormatWarning
from .layout import Layout, aux_layout, diag_layout, weight_layout
from .model import NNModel, TrueModel, regressor, rk4
from .observer import ObserverGains, design_observer
from .expression import Expression, parse_expression
from .plant import Box, Plant
from .plant_registry import build_plant, register_plant, registered_plants
from .plant_source import load_builder, plant_from_settings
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
from .network_settings import NetworkSettings
from .shaping import ReferenceShaping, reference_shaping
from .signals import Disturbance

__all__ = [
    # the design and its file
    "Design",
    "load_design",
    "save_design",
    "DESIGN_FORMAT",
    "DesignFormatWarning",
    "PlantSettings",
    "TimingSettings",
    "CompanionSettings",
    "BasisSettings",
    "ObserverSettings",
    "AdaptationSettings",
    "PredictorSettings",
    "ControllerSettings",
    "ReferenceSettings",
    "ScenarioSettings",
    "NetworkSettings",
    "BENCHMARK_DESIGNS",
    "pendulum_design",
    "pendulum_fast_design",
    "pendulum_eso_design",
    "van_der_pol_design",
    "third_order_design",
    # plants
    "Plant",
    "Box",
    "register_plant",
    "build_plant",
    "registered_plants",
    "plant_from_settings",
    "load_builder",
    "parse_expression",
    "Expression",
    # derived parts and models
    "RBFBasis",
    "ObserverGains",
    "design_observer",
    "ExtendedObserverGains",
    "design_extended_observer",
    "ReferenceShaping",
    "reference_shaping",
    "NNModel",
    "TrueModel",
    "regressor",
    "rk4",
    # predictors
    "PredictorKind",
    "PredictorStep",
    "register_predictor",
    "unregister_predictor",
    "predictor_kind",
    "predictor_kinds",
    "registered_predictors",
    # the loop
    "controller_step",
    "plant_step",
    "loop_step",
    "loop_rollout",
    "LoopRollout",
    "network_bounds",
    "initial_controller_state",
    "estimate_copies",
    "initial_loop_state",
    # layouts
    "Layout",
    "controller_layout",
    "loop_layout",
    "weight_layout",
    "aux_layout",
    "diag_layout",
    # signals
    "Disturbance",
]
