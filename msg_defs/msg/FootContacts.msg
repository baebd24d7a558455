# Ground contact of all four feet at one instant (the physics twin's contact solver).
# Arrays are parallel and matched by leg name.

std_msgs/Header header                  # stamp: simulation time; frame_id: "odom" (world)

string[] leg_name                       # "rf", "lf", "rh", "lh"
geometry_msgs/Vector3[] force           # ground force on the foot, world frame, N (0 in the air)
bool[] contact                          # true while the foot touches the ground
