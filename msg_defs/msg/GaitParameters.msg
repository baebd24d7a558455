# The active trot gait (paper Eq. 38-41, Table 4). Published reliable + transient local.

std_msgs/Header header              # stamp: when this gait became active

float64 step_length                 # S, m
float64 gait_cycle                  # T, s
float64 step_height                 # H, m
float64 standing_height             # H0, m
float64 duty_cycle                  # beta, dimensionless, 0 < beta < 1
float64 velocity                    # body velocity the energy cost divides by, m/s
                                    # (paper: 2S/T, Eq. 38; physical: S/(beta*T))
string support_model                # "trunk", "physical" or "paper" (docs/model.md)

builtin_interfaces/Time cycle_start # when this gait begins: its phase 0, the RF/LH touchdown
float64 blend_duration              # s over which the trajectory blends from the previous gait
                                    # into this one, starting at cycle_start (0: no blend)
