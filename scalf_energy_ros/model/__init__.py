"""Pure model core of SCalf's energy (numpy only; no ROS import anywhere below this package).

Modules follow the paper: ``kinematics`` (Eq. 1-4), ``dynamics`` (Eq. 5-16), ``forces``
(Eq. 17-33), ``hydraulics`` (Eq. 35, 36, 42, 44), ``trajectory`` (Eq. 38-41), ``support``
(the two support models), ``robot_model`` (the forward path), ``energy`` (Eq. 34, 37),
``feasibility`` and ``sensors`` (the sensor path from cylinder samples to energy).
"""
from .description.config import load_config, load_params, robot_from_params, gait_from_params
from .prediction.energy import EnergyPrediction, predict_energy
from .errors import (ConfigError, InvalidParameterError, ModelError, StrokeLimitError,
                     UnreachableError)
from .description.params import (GAIT_PARAMETER_NAMES, SUPPORT_MODELS, Gait, RobotParameters,
                     validate_gait, validate_support_model)

__all__ = [
    "ConfigError", "EnergyPrediction", "GAIT_PARAMETER_NAMES", "Gait", "InvalidParameterError",
    "ModelError", "RobotParameters", "SUPPORT_MODELS", "StrokeLimitError", "UnreachableError",
    "gait_from_params", "load_config", "load_params", "predict_energy", "robot_from_params",
    "validate_gait", "validate_support_model",
]
