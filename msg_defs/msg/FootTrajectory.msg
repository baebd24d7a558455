# Foot targets of all four legs at one instant (paper Eq. 39-41), trot phasing.
# Arrays are parallel and matched by leg name. Positions and velocities of each leg are
# expressed in that leg's hip frame {O_h} (x forward, z up, REP-103), whose id is in frame_id
# ("<leg>_hip" by default); header.frame_id is the body frame the hips are fixed in.

std_msgs/Header header                  # stamp: the setpoint's time; frame_id: "base_link"

string[] leg_name                       # "rf", "lf", "rh", "lh"
string[] frame_id                       # each leg's hip frame, e.g. "rf_hip"
geometry_msgs/Point[] position          # foot position in the hip frame, m (y = 0: sagittal)
geometry_msgs/Vector3[] velocity        # foot velocity in the hip frame, m/s
geometry_msgs/Vector3[] acceleration    # foot acceleration in the hip frame, m/s^2
bool[] stance                           # true in the stance phase, false in swing
float64[] cycle_phase                   # phase of the leg's own cycle, [0, 1); 0 = touchdown
