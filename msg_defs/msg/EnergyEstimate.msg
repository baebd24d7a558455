# Live energy estimate of SCalf from its cylinder sensors (paper Eq. 34-37, 42-44).

std_msgs/Header header

# Per leg, parallel arrays matched by leg name ("rf", "lf", "rh", "lh").
string[] leg_name
float64[] leg_mechanical_power      # sum over the leg's joints of |tau * theta_dot|, W
float64[] leg_friction_power        # sum over the leg's cylinders of f_f(x_p') * x_p', W
float64[] leg_total_power           # mechanical + friction, W
float64[] leg_energy                # energy of the leg since start, J

# Per actuator, parallel arrays matched by actuator name.
string[] actuator_name
float64[] joint_angle               # theta, rad (Eq. 42)
float64[] joint_velocity            # theta_dot, rad/s (Eq. 43)
float64[] joint_torque              # tau, N m (Eq. 44)
float64[] cylinder_velocity         # x_p', m/s
float64[] actuator_power            # |tau * theta_dot| + f_f * x_p', W

float64 total_power                 # robot, W
float64 energy                      # robot energy since start, J
float64 distance                    # body travel since start, m
string distance_source              # "odometry" or "gait_velocity"
float64 energy_cost                 # J/m over the last whole gait cycles (NaN never published:
                                    # 0 until one whole cycle is seen)
float64 energy_cost_since_start     # J/m
float64 mean_power                  # W, since start
float64 cost_of_transport           # energy_cost / (M g), dimensionless

uint32 cycles_completed             # whole gait cycles integrated
uint32 cycles_without_odometry      # of them, cycles whose odometry never came (distance from
                                    # the gait's velocity instead)
float64 cycle_stance_energy         # last whole cycle, robot, J
float64 cycle_swing_energy          # last whole cycle, robot, J
float64 cycle_total_energy          # last whole cycle, robot, J
float64 cycle_start                 # last whole cycle: its start and end, s (the gait
float64 cycle_end                   # schedule's clock, as header.stamp; 0 until one)
float64 cycle_distance              # last whole cycle: its distance, m

float64 predicted_energy_cost       # the model's E_cost for the active gait, J/m (0 if unknown)
float64 energy_cost_ratio           # energy_cost / predicted_energy_cost (0 if unknown)

uint64 samples_used
uint64 samples_rejected
uint64 gaps                         # gaps longer than the limit, bridged as missing data
