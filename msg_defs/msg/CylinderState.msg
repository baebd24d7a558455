# State of the hydraulic cylinders of SCalf, as its length and force sensors report it.
# Like sensor_msgs/JointState: the arrays are parallel and matched by actuator name, never by
# index; all arrays have the same size.

std_msgs/Header header    # stamp: time of measurement; frame_id: unused ("" or "base_link")

string[] name             # actuator names, e.g. "rf_hip_cylinder", "rf_knee_cylinder"
float64[] length          # cylinder length c_i between its two mounts, m (Eq. 36, 42)
float64[] force           # cylinder force f_i, N; positive when it produces positive joint
                          # torque through Eq. 44 (tau = f * a * sin(psi))
