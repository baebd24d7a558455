# The hydraulic side of SCalf, as its chamber pressure transducers and the supply's pressure
# transducer and flow meter report it. Like CylinderState: the arrays are parallel and matched
# by actuator name, never by index; name, pressure_a and pressure_b have the same size.
# A stamp equal to a CylinderState's is the same instant: `scalf-energy calibrate` pairs them
# to fit the seals' friction (Eq. 35) and the valves' leakage (docs/calibration.md).

std_msgs/Header header    # stamp: time of measurement; frame_id: unused ("" or "base_link")

string[] name             # actuator names, as in CylinderState ("rf_hip_cylinder", ...)
float64[] pressure_a      # piston-side chamber pressure, Pa (absolute)
float64[] pressure_b      # rod-side chamber pressure, Pa (absolute)
float64 supply_pressure   # pressure line at the pump, Pa; NaN: not measured
float64 supply_flow       # flow into the pressure line, m^3/s; NaN: not measured
