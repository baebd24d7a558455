# The energy optimizer's state: closed-loop energy seeking on the robot (energy_optimizer).
# Published reliable + transient local on scalf/optimizer_state, on every change and at
# state_rate.

std_msgs/Header header

string phase                        # waiting, commanding, settling, measuring, paused, done
string reason                       # why paused or done, or the last measurement's status
uint32 trial                        # the current trial's number (0 before the first)
uint32 evaluations                  # gaits measured so far
uint32 budget                       # gaits to measure at most
float64 target_velocity             # commanded speed, m/s

GaitParameters candidate            # the gait being measured (zero when none)
float64 measured_energy_cost        # the last measurement, at the joints, J/m (0 before one)
float64 measured_velocity           # its speed, m/s
bool measurement_counts             # whether it counted (clean, and the speed within the band)

GaitParameters best                 # the best measured gait so far (zero when none)
float64 best_energy_cost            # its measured energy cost at the joints, J/m (0 when none)

string objective                    # what the search minimises: joint, or supply (the pump's)
float64 measured_supply_energy_cost # the last measurement at the pump, J/m (0: none)
float64 best_supply_energy_cost     # the best gait's at the pump, J/m (0 when none)
