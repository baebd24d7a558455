# Live energy estimate of SCalf from its cylinder sensors (paper Eq. 34-37, 42-44).
# Generated from scalf_energy_ros/monitor/fields.py (python -m scalf_energy_ros.monitor.fields --write): edit the table there.

std_msgs/Header header

# Per leg, parallel arrays matched by leg name ("rf", "lf", "rh", "lh").
string[] leg_name  # the legs, in the order of the per-leg arrays
float64[] leg_mechanical_power  # sum over the leg's joints of |tau * theta_dot|, the latest sample, W
float64[] leg_friction_power  # sum over the leg's cylinders of f_f(x_p') * x_p', the latest sample, W
float64[] leg_total_power  # mechanical + friction, W
float64[] leg_energy  # energy of the leg since start, J

# Per actuator, parallel arrays matched by actuator name.
string[] actuator_name  # the actuators, in the order of the per-actuator arrays
float64[] joint_angle  # theta (Eq. 42), rad
float64[] joint_velocity  # theta_dot (Eq. 43), rad/s
float64[] joint_torque  # tau (Eq. 44), N m
float64[] cylinder_velocity  # x_p', m/s
float64[] actuator_power  # |tau * theta_dot| + f_f * x_p', W
float64[] actuator_energy  # energy of each actuator since start, J
float64 total_power  # robot, the latest sample, W
float64 energy  # robot energy since start (every actuator), J
float64 distance  # body travel since start, m
string distance_source  # "odometry" or "gait_velocity"
float64 energy_cost  # over the last `cost_window_cycles` whole gait cycles (NaN never published: 0 until one whole cycle is seen), J/m
float64 energy_cost_since_start  # energy / distance since start, J/m
float64 mean_power  # since start, W
float64 cost_of_transport  # energy_cost / (M g)
uint32 cycles_completed  # whole gait cycles integrated
uint32 cycles_without_odometry  # of them, cycles whose odometry never came (distance from the gait's velocity instead)
float64 cycle_stance_energy  # last whole cycle, robot, J
float64 cycle_swing_energy  # last whole cycle, robot, J
float64 cycle_total_energy  # last whole cycle, robot, J
float64 cycle_start  # last whole cycle: its start (the gait schedule's clock, as header.stamp; 0 until one), s
float64 cycle_end  # last whole cycle: its end, s
float64 cycle_distance  # last whole cycle: its distance, m
uint32 cycle_samples  # last whole cycle: the samples integrated in it (a cycle heard whole has T x rate; fewer: samples lost in bursts shorter than max_gap, bridged)
float64 predicted_energy_cost  # the model's E_cost for the active gait (0 if unknown), J/m
float64 energy_cost_ratio  # energy_cost / predicted_energy_cost (0 if unknown)
uint64 samples_used  # samples integrated
uint64 samples_rejected  # samples refused by the sensor rules
uint64 gaps  # gaps longer than max_gap, bridged as missing data

# The supply side (docs/hydraulics.md): what the pump pays for the same samples. A
# valve-controlled cylinder draws oil at the supply pressure whatever its load; the servo valve
# throttles the difference into heat.
string supply_mode  # pressure_compensated, fixed_displacement or load_sensing
float64[] leg_supply_power  # per leg: p_s x the oil its cylinders draw (+ leakage), W
float64[] leg_valve_loss_power  # per leg: throttling in its servo valves, W
float64[] leg_supply_energy  # per leg, since start, J
float64[] actuator_supply_power  # per actuator (actuator_name order), W
float64[] actuator_supply_energy  # per actuator, since start (its valve's leakage included), J
float64[] actuator_valve_loss_power  # per actuator: throttling in its servo valve, the latest sample, W
float64[] actuator_leakage_power  # per actuator: its valve's leakage at the supply pressure, W
float64[] actuator_supply_flow  # per actuator: the oil its valve draws from the pressure line (leakage included), the latest sample, m^3/s
float64 supply_power  # the pump's hydraulic output (fixed displacement: with the relief), W
float64 shaft_power  # supply_power / pump_efficiency, W
float64 valve_loss_power  # robot, W
float64 leakage_power  # robot, W
float64 supply_energy  # the pump's, since start, J
float64 valve_loss_energy  # since start, J
float64 leakage_energy  # since start, J
float64 relief_loss_energy  # fixed_displacement's surplus over the relief valve, J
float64 shaft_energy  # since start, J
float64 hydraulic_efficiency  # energy / supply_energy (0 until the supply paid)
float64 supply_energy_cost  # the pump's, over the same last whole cycles as energy_cost, J/m
float64 cycle_supply_energy  # last whole cycle, the pump's, J
float64 predicted_supply_energy_cost  # the model's (0 if unknown), J/m
float64 supply_energy_cost_ratio  # supply_energy_cost / predicted_supply_energy_cost
uint64 samples_beyond_supply  # samples with a force beyond what p_s gives (counted, bounded)
